"""Glove runs as streams (`hapticsim.replay`): the codec, the loop signals, the replay plant.

A glove stream is one episode of `GloveAssistLoop` (20 Hz): per control tick the
`GloveFrame` (time_s, mcp_rad, motor_rad, sea_rad, sea_torque_nm, pot_sample_time_s,
faults), the applied `GloveCommand` (motor_ref_rad) and the loop signals of
`GLOVE_SIGNAL_UNITS`: the prediction the tick's command used (the predicted grasp's
index into ``device["grasps"]``, its probability and all of them), Eq. 22's authority w,
u_p and u_u (NaN where a command was given from outside, e.g. an agent), the predicted
grasp's MCP targets and the target of the grasp the wearer was asked to make (the
protocol's; NaN where none is known). ``device`` holds the motor ranges and the
predictor's grasps, ``provenance`` the protocol (grasp, impairment, mode and gain,
predictor, seed), so a replay runs the same predictor and assist on the recorded frames.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.replay import RecordedStream, ReplayPlant, StreamWriter, read_stream
from hapticsim.systems.glove.frames import GLOVE_DIGITS, GloveCommand, GloveFrame

#: Loop signals of one glove control tick and their units (see the module docstring).
GLOVE_SIGNAL_UNITS: dict[str, str] = {
    "w": "1",  # Eq. 22 authority of the prediction in the tick's command (0 for a given command)
    "predicted": "1",  # index of the predicted grasp the command used (-1 without a predictor)
    "probability": "1",  # its probability P(k*) (NaN without a predictor)
    "probabilities": "1",  # P(grasp) of every grasp of device["grasps"] (n_grasps,)
    "u_p_rad": "rad",  # Eq. 22's prediction command (5,), NaN for a given command
    "u_u_rad": "rad",  # Eq. 22's user command (5,), NaN for a given command
    "predicted_target_rad": "rad",  # MCP targets of the predicted grasp (5,), NaN without one
    "target_rad": "rad",  # MCP targets of the grasp the wearer was asked to make (5,), NaN if unknown
}


class GloveStreamCodec:
    """`hapticsim.replay.StreamCodec` for `GloveFrame` and `GloveCommand`."""

    system = "glove"
    frame_units = {"time_s": "s", "mcp_rad": "rad", "motor_rad": "rad", "sea_rad": "rad", "sea_torque_nm": "N m",
                   "pot_sample_time_s": "s", "faults": "names"}
    command_units = {"motor_ref_rad": "rad"}

    def encode_frame(self, frame: GloveFrame) -> dict[str, Any]:
        return {"time_s": frame.time_s, "mcp_rad": frame.mcp_rad, "motor_rad": frame.motor_rad,
                "sea_rad": frame.sea_rad, "sea_torque_nm": frame.sea_torque_nm,
                "pot_sample_time_s": frame.pot_sample_time_s, "faults": ",".join(frame.faults)}

    def decode_frame(self, fields: Mapping[str, Any]) -> GloveFrame:
        faults = str(fields["faults"])
        return GloveFrame(time_s=float(fields["time_s"]), mcp_rad=fields["mcp_rad"], motor_rad=fields["motor_rad"],
                          sea_rad=fields["sea_rad"], sea_torque_nm=fields["sea_torque_nm"],
                          pot_sample_time_s=float(fields["pot_sample_time_s"]),
                          faults=tuple(faults.split(",")) if faults else ())

    def encode_command(self, command: GloveCommand) -> dict[str, Any]:
        return {"motor_ref_rad": command.motor_ref_rad}

    def decode_command(self, fields: Mapping[str, Any]) -> GloveCommand:
        return GloveCommand(fields["motor_ref_rad"])


GLOVE_CODEC = GloveStreamCodec()


def device_constants(plant: Any, grasps: tuple[str, ...]) -> dict[str, Any]:
    """The plant constants a replay needs (motor ranges) and the predictor's grasps, as JSON."""
    device: dict[str, Any] = {"digits": list(GLOVE_DIGITS), "grasps": list(grasps),
                              "ctrl_low_rad": np.asarray(plant.ctrl_low).tolist(),
                              "ctrl_high_rad": np.asarray(plant.ctrl_high).tolist()}
    for name in ("pot_period_s", "pot_noise_rad", "sea_connected"):  # documentation of a simulated glove
        if hasattr(plant, name):
            device[name] = getattr(plant, name)
    return device


def glove_stream_writer(path: str | Path | None, plant: Any, grasps: tuple[str, ...],
                        provenance: Mapping[str, Any]) -> StreamWriter:
    """A `StreamWriter` for one glove episode on `plant` (`path=None`: in memory only)."""
    return StreamWriter(path, GLOVE_CODEC, plant.control_dt_s, GLOVE_SIGNAL_UNITS,
                        device=device_constants(plant, grasps), provenance=provenance)


class GloveReplayPlant(ReplayPlant[GloveFrame, GloveCommand]):
    """A glove `Plant` that replays a recorded glove stream (this module imports no MuJoCo).

    `apply` clips to the recorded motor ranges as the glove did (`np.clip`), so the
    commands it returns compare with the recorded applied ones. `truth` is None and
    there is no hand to drive (`hand` is None): the recorded wearer moved the frames.
    """

    hand = None

    def __init__(self, stream: RecordedStream) -> None:
        super().__init__(stream, GLOVE_CODEC)
        device = stream.meta.get("device") or {}
        try:
            self.ctrl_low = np.array(device["ctrl_low_rad"], dtype=np.float64)
            self.ctrl_high = np.array(device["ctrl_high_rad"], dtype=np.float64)
            self.grasps = tuple(str(g) for g in device["grasps"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{stream.path}: device metadata lacks the glove's motor ranges ({exc})") from None
        for name in GLOVE_CODEC.frame_units:
            if name not in stream.frames:
                raise ConfigError(f"{stream.path}: not a glove stream (no frame field {name!r})")
        missing = sorted(set(GLOVE_SIGNAL_UNITS) - set(stream.signals))
        if missing:
            raise ConfigError(f"{stream.path}: the glove loop signals {', '.join(missing)} are missing")

    @classmethod
    def from_file(cls, path: str | Path) -> "GloveReplayPlant":
        return cls(read_stream(path, system="glove"))

    @property
    def protocol(self) -> dict[str, Any]:
        """The recorded run's provenance (grasp, impairment, mode, predictor, seed, ...)."""
        return dict(self.stream.meta.get("provenance") or {})

    @property
    def target_rad(self) -> np.ndarray:
        """The recorded target of the grasp the wearer was asked to make (NaN if unknown)."""
        targets = self.stream.signals["target_rad"]
        return np.array(targets[0] if len(targets) else np.full(len(GLOVE_DIGITS), np.nan), dtype=np.float64)

    def apply(self, command: GloveCommand) -> GloveCommand:
        return super().apply(GloveCommand(np.clip(command.motor_ref_rad, self.ctrl_low, self.ctrl_high)))
