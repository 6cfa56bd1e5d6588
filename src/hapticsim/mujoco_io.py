"""Small MuJoCo helpers every plant and env shares: named sensor lookup, the control
period's physics steps, offscreen camera."""

from __future__ import annotations

import mujoco
import numpy as np

from hapticsim.errors import ConfigError


def substeps_per_period(model: mujoco.MjModel, control_dt_s: float) -> int:
    """Physics steps in one control period; ConfigError unless it is a whole multiple >= 1."""
    substeps = control_dt_s / model.opt.timestep
    if abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
        raise ConfigError(f"control_dt_s={control_dt_s} is not a whole multiple of the "
                          f"model timestep {model.opt.timestep}")
    return int(round(substeps))


def sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    """The slice of `sensordata` holding sensor `name`; ValueError listing the sensors otherwise."""
    sensor_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    if sensor_id < 0:
        names = [model.sensor(i).name for i in range(model.nsensor)]
        raise ValueError(f"sensor {name!r} not in the model; available: {names}")
    start = int(model.sensor_adr[sensor_id])
    return slice(start, start + int(model.sensor_dim[sensor_id]))


class OffscreenCamera:
    """A free camera rendering RGB frames headless (MUJOCO_GL=egl), created on first use."""

    def __init__(self, model: mujoco.MjModel, height: int, width: int, distance: float,
                 azimuth: float, elevation: float) -> None:
        self.model, self.size = model, (height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.distance, self.camera.azimuth, self.camera.elevation = distance, azimuth, elevation
        self._renderer: mujoco.Renderer | None = None

    def render(self, data: mujoco.MjData, lookat: np.ndarray) -> np.ndarray:
        """An (height, width, 3) uint8 image looking at `lookat` [m, world frame]."""
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, *self.size)
        self.camera.lookat[:] = lookat
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
