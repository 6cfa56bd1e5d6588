"""The planar 2-DoF contact-sensing finger (platform-a) as a plant: MuJoCo behind a frame seam.

Everything above this module sees `FingerFrame`s (the F/T wrench in the sensor frame with
a Nano17-like sensor model, joint angles) and sends joint position references; a hardware
plant for the real finger would fill the same frame. The scene is
`assets/finger2dof_mjcf/scene_<object>.xml` (see its README: frames, sensors, stage).
Sensors are read from `sensordata` through indices computed once at load time.

F/T model (Nano17-like, `FtSensorParams`), applied at the 500 Hz physics rate:
  1. the environment's wrench on the tip in the sensor frame (the ICS convention of
     `sensing/ics.py`, Eq. 1 of the exploration paper): f = -f_s - R^T m g,
     t = -t_s - R^T (r_com x m g), the tip's weight removed (what taring does);
  2. a first-order DAQ low-pass (default 50 Hz cutoff; ASSUMPTION, the paper names no
     filter), sampled at the control rate;
  3. white Gaussian noise, force SD 0.003 N and torque SD 1.5e-5 N m (ASSUMPTION: about
     half a count of the resolution below, typical of a Nano17 on a quiet DAQ; the paper
     gives no figure);
  4. quantisation to the Nano17 SI-25-0.25 resolution: 1/160 N and 1/32 N mm;
  5. steps 3-4 per DAQ sample, `samples_per_period` of them averaged into each control
     period's reading (default 72: the paper's DAQ updates at 7200 Hz, Sec. 2, and the
     100 Hz loop reads it once per period; that the software averages the samples is
     our ASSUMPTION). The noise dithers the quantiser, so the average resolves below one
     count; with 1 sample the contact point that the ICS finds from a 0.4 N contact
     jumps by about 0.15 mm between periods (the force counts are 1.6 % of it, times the
     ~15 mm lever of the tip's end), with 72 by a few hundredths.

Joint servos (`JointServoParams`), run at the 500 Hz physics rate: the Maxon position
loops of Sec. 2 seen from the 100 Hz controller. Each physics step the MuJoCo servo's
reference r moves toward the commanded angle with a first-order lag (`time_constant_s`),
and an integral of the tracking error r - theta (`integral_gain_per_s`, clipped to
+-`integral_limit_rad`) is added, so that pushing into a rigid surface builds force
instead of stalling in the servo's compliance. The lag is identified from the paper's own
finger (Table 6, open loop): with S_v = 0.45 mm per 10 ms period the tip explored at
4.4-4.7 mm/s, i.e. it covered about a tenth of each commanded increment per period; a
first-order loop covers 1 - exp(-dt / tau) of it, which gives tau = 0.095 s. That one
number is fitted; the other rows of Table 6 and all force results are then predictions.

Stage modes (Sec. 4.1 and Fig. 10 of the exploration paper), all drawn from the rng seeded
at `reset`:
  * "fixed": the stage holds still;
  * "random": the linear guide of Fig. 10: every 0.5-2 s a 2-4 mm displacement of
    `stage_x` (random sign, kept within +-10 mm), ramped over 0.2-0.5 s;
  * "handheld": the object held by hand, on `stage_y` and `stage_z`: a slow drift that
    moves it 1-3 mm (peak, per axis) over an exploration (two raised-cosine components
    of 0.05-0.2 Hz, starting from rest: about one excursion per 5-10 s exploration, our
    reading of "the object was moving slightly (1-3 mm) during the exploration", Sec.
    4.1), plus postural tremor of 6-12 Hz whose peak acceleration is drawn from a
    triangular 0.0015-0.035 g distribution with mode 0.01 g (FACTS-person-and-devices:
    Lakie et al. 2015; Arch Neurol 1982), i.e. 0.003-0.24 mm of displacement, a/(2 pi f)^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hapticsim.assets import asset_path
from hapticsim.errors import ConfigError
from hapticsim.mujoco_io import OffscreenCamera, sensor_slice, substeps_per_period
from hapticsim.plant import PlantStatus
from hapticsim.systems.finger.frames import KEYFRAMES, FingerCommand, FingerFrame, FingerStart
from hapticsim.systems.finger.truth import TipContact, TipContactProbe

__all__ = ["FINGER_OBJECTS", "STAGE_MODES", "FtSensorParams", "JointServoParams", "FingerFrame", "FingerCommand",
           "FingerStart", "FingerTruth", "FingerSimTruth", "FingerMujocoPlant"]

#: Objects of the finger scenes (Fig. 9 of the exploration paper), one scene file each.
FINGER_OBJECTS: tuple[str, ...] = (
    "smooth_plate", "high_friction_plate", "rough_plate", "convex_pattern", "concave_pattern",
    "bulb", "cup", "bottle", "sponge", "soft_sponge_on_plastic", "finger_like", "spring",
)
#: How the object's stage moves during an exploration (see the module docstring).
STAGE_MODES: tuple[str, ...] = ("fixed", "random", "handheld")


@dataclass(frozen=True)
class FtSensorParams:
    """Nano17-like F/T sensor model (see the module docstring for the sources)."""

    force_resolution_n: float = 1.0 / 160.0
    torque_resolution_n_m: float = 1.0 / 32.0 * 1e-3
    force_noise_sd_n: float = 0.003
    torque_noise_sd_n_m: float = 1.5e-5
    cutoff_hz: float | None = 50.0
    samples_per_period: int = 72

    def __post_init__(self) -> None:
        n = self.samples_per_period
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"FtSensorParams.samples_per_period must be an int >= 1, got {n!r}")
        for name in ("force_resolution_n", "torque_resolution_n_m", "force_noise_sd_n",
                     "torque_noise_sd_n_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"FtSensorParams.{name} must be >= 0, got {value!r}")
        if self.cutoff_hz is not None and not (math.isfinite(self.cutoff_hz) and self.cutoff_hz > 0):
            raise ConfigError(f"FtSensorParams.cutoff_hz must be > 0 or None, got {self.cutoff_hz!r}")


@dataclass(frozen=True)
class JointServoParams:
    """The joints' position loops as the 100 Hz controller sees them (module docstring).

    Attributes:
        time_constant_s: first-order lag of the reference (0.095 s, identified from
            Table 6 of the exploration paper); 0 = no lag.
        integral_gain_per_s: integral action on the tracking error [1/s] (ours).
        integral_limit_rad: clip of the integral term [rad] (ours).
    """

    time_constant_s: float = 0.095
    integral_gain_per_s: float = 20.0
    integral_limit_rad: float = 0.2

    def __post_init__(self) -> None:
        for name in ("time_constant_s", "integral_gain_per_s", "integral_limit_rad"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"JointServoParams.{name} must be >= 0, got {value!r}")


@dataclass(frozen=True)
class FingerTruth:
    """One instant of what the simulator knows and the real rig would not (tests, logs).

    Attributes:
        in_contact: MuJoCo's `finger_tip_contact` sensor found a tip-object contact.
        contact_force_world_n: (3,) force the tip applies to the object, world frame [N].
        stage_pos_m: (3,) stage_x, stage_y, stage_z [m].
    """

    in_contact: bool
    contact_force_world_n: np.ndarray
    stage_pos_m: np.ndarray


class FingerSimTruth:
    """The finger's `SimTruth`: MuJoCo's ground truth, kept out of `FingerFrame`.

    Readings (each at the current instant): `contact()` (contact flag, true contact force,
    stage position), `true_wrench()` (the noise-free, unfiltered F/T wrench),
    `joint_pos_rad()`, `stage_pos_m()` and `tip_contact()` (the true contact point on the
    tip, `truth.TipContactProbe`). `model` and `data` are the simulator itself, for
    sim-only tools (the ICS accuracy benchmark, rendering).
    """

    def __init__(self, plant: "FingerMujocoPlant") -> None:
        self._plant = plant
        self.model = plant.model
        self.data = plant.data
        self._probe: TipContactProbe | None = None

    def contact(self) -> FingerTruth:
        p = self._plant
        c = self.data.sensordata[p._contact_sel]
        return FingerTruth(in_contact=bool(c[0] > 0), contact_force_world_n=c[1:4].copy(),
                           stage_pos_m=self.data.qpos[p._stage_qadr].copy())

    def true_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """The unfiltered, noise-free, weight-compensated wrench (force N, torque N m)."""
        raw = self._plant._read_raw()
        return raw[:3].copy(), raw[3:].copy()

    def joint_pos_rad(self) -> np.ndarray:
        return self.data.qpos[self._plant._joint_qadr].copy()

    def stage_pos_m(self) -> np.ndarray:
        return self.data.qpos[self._plant._stage_qadr].copy()

    def tip_contact(self) -> TipContact | None:
        """The tip's true contact reduced to one point in {E} (None when not touching)."""
        if self._probe is None:
            self._probe = TipContactProbe(self.model)
        return self._probe.read(self.data)


class FingerMujocoPlant:
    """MuJoCo finger pressing on one object of Fig. 9 carried by the Fig. 10 stage.

    A `hapticsim.plant.Plant[FingerFrame, FingerCommand]`: `reset(seed)` goes to
    `start` (a `FingerStart`: keyframe and stage offset, changed with `set_start` before
    a reset), `apply` clamps the joint references to the joint ranges and returns what
    was sent, `step` advances one control period, `status` reports MuJoCo's warnings,
    and `truth` is a `FingerSimTruth`.

    Args:
        object_name: one of FINGER_OBJECTS.
        control_dt_s: control period (0.01 s = 100 Hz, Sec. 2); a whole multiple of the
            2 ms model timestep.
        stage_mode: one of STAGE_MODES.
        sensor: the F/T sensor model.
        servo: the joint position loops.
        start: where `reset` starts (default: keyframe "hover", stage at 0).
    """

    def __init__(self, object_name: str = "smooth_plate", control_dt_s: float = 0.01,
                 stage_mode: str = "fixed", sensor: FtSensorParams | None = None,
                 servo: JointServoParams | None = None, start: FingerStart | None = None) -> None:
        if object_name not in FINGER_OBJECTS:
            raise ConfigError(f"unknown object {object_name!r}; valid: {', '.join(FINGER_OBJECTS)}")
        if stage_mode not in STAGE_MODES:
            raise ConfigError(f"unknown stage_mode {stage_mode!r}; valid: {', '.join(STAGE_MODES)}")
        self.object_name = object_name
        self.stage_mode = stage_mode
        self.sensor_params = sensor or FtSensorParams()
        self.servo_params = servo or JointServoParams()
        path = asset_path("finger2dof_mjcf", f"scene_{object_name}.xml")
        self.model = mujoco.MjModel.from_xml_path(str(path))
        self.data = mujoco.MjData(self.model)
        m = self.model
        substeps = substeps_per_period(m, control_dt_s)
        self.substeps = substeps
        self.control_dt_s = float(control_dt_s)
        self._force_sel = sensor_slice(m, "finger_tip_force")
        self._torque_sel = sensor_slice(m, "finger_tip_torque")
        self._contact_sel = sensor_slice(m, "finger_tip_contact")
        self._jpos_index = np.array([sensor_slice(m, f"finger_j{i}_pos").start for i in (1, 2)])
        self._jvel_index = np.array([sensor_slice(m, f"finger_j{i}_vel").start for i in (1, 2)])
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "finger_tip_ft")
        self._tip_body = int(m.site_bodyid[self._site])
        self._tip_mass = float(m.body_subtreemass[self._tip_body])
        self._weight_world = self._tip_mass * m.opt.gravity.copy()
        d0 = mujoco.MjData(m)
        mujoco.mj_forward(m, d0)
        r = d0.site_xmat[self._site].reshape(3, 3).T @ (d0.xipos[self._tip_body] - d0.site_xpos[self._site])
        skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        self._weight_map = np.vstack([np.eye(3), skew])  # sensor-frame weight -> its wrench
        self._keys = {k: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, k) for k in KEYFRAMES}
        self.joint_low = m.actuator_ctrlrange[:2, 0].copy()
        self.joint_high = m.actuator_ctrlrange[:2, 1].copy()
        self._stage_qadr = np.array([m.jnt_qposadr[m.joint(f"stage_{a}").id] for a in "xyz"])
        self._joint_qadr = np.array([m.jnt_qposadr[m.joint(f"finger_j{i}").id] for i in (1, 2)])
        sp, h = self.servo_params, m.opt.timestep
        self._lag = 1.0 if sp.time_constant_s == 0 else 1.0 - math.exp(-h / sp.time_constant_s)
        self._ki_h = sp.integral_gain_per_s * h
        self._raw = np.zeros(6)
        self._filtered = np.zeros(6)
        self._filtered_site = np.zeros(6)
        index = np.r_[np.arange(self._force_sel.start, self._force_sel.stop),
                      np.arange(self._torque_sel.start, self._torque_sel.stop)]
        contiguous = bool(np.all(np.diff(index) == 1))
        self._site_sensors = slice(int(index[0]), int(index[-1]) + 1) if contiguous else index
        cutoff = self.sensor_params.cutoff_hz
        self._alpha = 1.0 if cutoff is None else 1.0 - math.exp(-2.0 * math.pi * cutoff * m.opt.timestep)
        self.start = start or FingerStart()
        self.truth = FingerSimTruth(self)
        self._camera: OffscreenCamera | None = None
        self.reset(seed=0)

    # -- plant interface --------------------------------------------------------------
    def set_start(self, start: FingerStart) -> None:
        """Where the next `reset` starts (keyframe and stage x offset)."""
        if not isinstance(start, FingerStart):
            raise TypeError(f"start must be a FingerStart, got {type(start).__name__}")
        self.start = start

    def reset(self, seed: int | None = None) -> FingerFrame:
        """Keyframe `start.keyframe`, stage at (start.stage_x_offset_m, 0, 0), new stage plan."""
        m, d = self.model, self.data
        offset = self.start.stage_x_offset_m
        mujoco.mj_resetDataKeyframe(m, d, self._keys[self.start.keyframe])
        d.qpos[self._stage_qadr[0]] = offset
        d.ctrl[2] = offset
        mujoco.mj_forward(m, d)
        self._target = d.ctrl[:2].copy()
        self._reference = d.ctrl[:2].copy()
        self._integral = np.zeros(2)
        self._rng = np.random.default_rng(seed)
        self._stage_home = np.array([offset, 0.0, 0.0])
        self._plan_stage()
        self._t0 = float(d.time)
        self._faults: tuple[str, ...] = ()
        self._filtered_site[:] = self.data.sensordata[self._site_sensors]
        self._filtered[:] = self._read_raw()
        return self._frame()

    @property
    def command(self) -> FingerCommand:
        """The joint references held now (after `reset`: the keyframe's)."""
        return FingerCommand(self._target)

    def apply(self, command: FingerCommand) -> FingerCommand:
        """Hold joint references (theta_1, theta_2) [rad], clipped to the joint ranges;
        returns the clipped command. The servos go there through `JointServoParams`
        during the next `step`."""
        if not isinstance(command, FingerCommand):
            raise TypeError(f"command must be a FingerCommand, got {type(command).__name__}")
        self._target = np.clip(command.joint_ref_rad, self.joint_low, self.joint_high)
        return FingerCommand(self._target)

    def step(self) -> FingerFrame:
        """One control period: stage update, `substeps` physics steps (servo loop, DAQ filter), sample."""
        m, d = self.model, self.data
        d.ctrl[2:5] = self._stage_target(float(d.time) - self._t0)
        alpha, filtered, sensors = self._alpha, self._filtered_site, self._site_sensors
        lag, ki_h, limit = self._lag, self._ki_h, self.servo_params.integral_limit_rad
        (t0, t1), (r0, r1), (i0, i1) = self._target.tolist(), self._reference.tolist(), self._integral.tolist()
        (lo0, lo1), (hi0, hi1) = self.joint_low.tolist(), self.joint_high.tolist()
        a0, a1 = int(self._joint_qadr[0]), int(self._joint_qadr[1])
        qpos, ctrl, sd = d.qpos, d.ctrl, d.sensordata
        for _ in range(self.substeps):  # scalar arithmetic: 2 joints, 5 substeps a period
            r0 += lag * (t0 - r0)
            r1 += lag * (t1 - r1)
            if ki_h:
                i0 = min(max(i0 + ki_h * (r0 - qpos[a0]), -limit), limit)
                i1 = min(max(i1 + ki_h * (r1 - qpos[a1]), -limit), limit)
            ctrl[0] = min(max(r0 + i0, lo0), hi0)
            ctrl[1] = min(max(r1 + i1, lo1), hi1)
            mujoco.mj_step(m, d)
            filtered += alpha * (sd[sensors] - filtered)
        self._reference[:] = (r0, r1)
        self._integral[:] = (i0, i1)
        self._filtered[:] = self._compensate(filtered)
        if not all(map(math.isfinite, d.qpos.tolist())):
            self._faults = ("physics_diverged",)
            raise FloatingPointError("physics diverged (NaN in qpos)")
        return self._frame()

    def status(self) -> PlantStatus:
        """Faults and MuJoCo's warning counters since the last reset."""
        return PlantStatus(faults=self._faults, warnings=int(sum(w.number for w in self.data.warning)))

    def render(self, height: int, width: int) -> np.ndarray:
        """An (height, width, 3) uint8 image of the finger and the object (sim only)."""
        if self._camera is None or self._camera.size != (height, width):
            self.close()
            self._camera = OffscreenCamera(self.model, height, width, distance=0.25, azimuth=90.0,
                                           elevation=-15.0)
        return self._camera.render(self.data, np.array([0.05, 0.0, 0.07]))

    def close(self) -> None:
        """Release the renderer, if one was made."""
        if self._camera is not None:
            self._camera.close()
            self._camera = None

    # -- internals ------------------------------------------------------------------------
    def _read_raw(self) -> np.ndarray:
        """Environment's wrench on the tip in the sensor frame, the tip's weight removed."""
        return self._compensate(self.data.sensordata[self._site_sensors])

    def _compensate(self, site_wrench: np.ndarray) -> np.ndarray:
        """-(site force, torque) less the tip's weight: the environment's wrench on the tip.

        The weight's wrench in the sensor frame is [I; skew(r)] R^T m g, with r the tip's
        centre of mass in the sensor frame (constant: both are fixed on the tip body). In
        `step` the DAQ filter runs on the site readings and the weight is removed with the
        period's final orientation (what taring does; the tip turns < 1 mrad per period,
        a weight error < 1e-4 N, far below one count).
        """
        rot = self.data.site_xmat[self._site].reshape(3, 3)
        raw = self._raw
        np.add(site_wrench, self._weight_map @ (self._weight_world @ rot), out=raw)
        np.negative(raw, out=raw)
        return raw

    def _frame(self) -> FingerFrame:
        p = self.sensor_params
        n = p.samples_per_period
        noise = self._rng.standard_normal((n, 6))
        force = self._filtered[:3] + p.force_noise_sd_n * noise[:, :3]
        torque = self._filtered[3:] + p.torque_noise_sd_n_m * noise[:, 3:]
        if p.force_resolution_n > 0:
            force = np.round(force / p.force_resolution_n) * p.force_resolution_n
        if p.torque_resolution_n_m > 0:
            torque = np.round(torque / p.torque_resolution_n_m) * p.torque_resolution_n_m
        force, torque = force.mean(axis=0), torque.mean(axis=0)
        sd = self.data.sensordata
        return FingerFrame(time_s=float(self.data.time), force_n=force, torque_n_m=torque,
                           joint_pos_rad=sd[self._jpos_index], joint_vel_rad_s=sd[self._jvel_index],
                           faults=self._faults)

    def _plan_stage(self) -> None:
        rng = self._rng
        if self.stage_mode == "random":
            # (start time, duration, displacement) of each move of the linear guide.
            moves, t, x = [], 0.0, 0.0
            while t < 600.0:
                t += rng.uniform(0.5, 2.0)
                dx = rng.uniform(2e-3, 4e-3) * rng.choice((-1.0, 1.0))
                if abs(x + dx) > 10e-3:
                    dx = -dx
                duration = rng.uniform(0.2, 0.5)
                moves.append((t, duration, dx))
                x += dx
                t += duration
            self._moves = np.array(moves)
        elif self.stage_mode == "handheld":
            amp = rng.uniform(1e-3, 3e-3, 2)  # peak drift per axis (y, z)
            split = rng.uniform(0.3, 0.7, 2)
            self._drift = [(amp[i] * split[i], rng.uniform(0.05, 0.2), amp[i] * (1 - split[i]),
                            rng.uniform(0.05, 0.2), rng.choice((-1.0, 1.0))) for i in range(2)]
            self._tremor = []
            for _ in range(2):
                freq = rng.uniform(6.0, 12.0)
                accel = rng.triangular(0.0015, 0.01, 0.035) * 9.81  # peak [m/s^2]
                self._tremor.append((accel / (2 * math.pi * freq) ** 2, freq, rng.uniform(0, 2 * math.pi)))

    def _stage_target(self, t: float) -> np.ndarray:
        target = self._stage_home.copy()
        if self.stage_mode == "random":
            start, duration, dx = self._moves.T
            progress = np.clip((t - start) / duration, 0.0, 1.0)
            target[0] += float(np.dot(progress, dx))
        elif self.stage_mode == "handheld":
            ramp = 1.0 - math.exp(-t / 0.2)
            for axis in range(2):
                a1, f1, a2, f2, sign = self._drift[axis]
                drift = 0.5 * (a1 * (1 - math.cos(2 * math.pi * f1 * t))
                               + a2 * (1 - math.cos(2 * math.pi * f2 * t)))
                ta, tf, tp = self._tremor[axis]
                tremor = ramp * ta * (math.sin(2 * math.pi * tf * t + tp) - math.sin(tp) * math.exp(-t / 0.2))
                target[1 + axis] += float(np.clip(sign * drift + tremor, -4.5e-3, 4.5e-3))
        return target
