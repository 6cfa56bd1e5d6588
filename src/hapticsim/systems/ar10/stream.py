"""AR10 runs as streams (`hapticsim.replay`): the codec, the loop signals, the replay plant.

An AR10 stream holds per control tick the `SensorFrame` (time_s, fingertip_force_n,
joint_pos_rad, faults), the applied `HandCommand` (joint_ref_rad) and the loop signals
of `AR10_SIGNAL_UNITS`; its ``device`` metadata holds the joint and actuator ranges and
its ``provenance`` the protocol (object, user, controller, seed, task parameters), so a
replay runs the same protocol on the recorded frames.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.replay import RecordedStream, ReplayPlant, StreamWriter, read_stream
from hapticsim.systems.ar10.frames import AR10_JOINTS, HandCommand, SensorFrame

#: Loop signals of one AR10 control tick and their units.
AR10_SIGNAL_UNITS: dict[str, str] = {
    "force_ref_n": "N",  # F_ref of the tick
    "sigma_input": "1",  # the person's (or an autonomous controller's) closure command
    "gains": "rad/s per unit sigma",  # K_T, K_I, K_M (3,)
    "vibration": "1",  # vibrotactile intensity nu of Eq. 11
    "cue": "1",  # +1 close a bit, -1 open a bit, 0 none
}


class Ar10StreamCodec:
    """`hapticsim.replay.StreamCodec` for `SensorFrame` and `HandCommand`."""

    system = "ar10"
    frame_units = {"time_s": "s", "fingertip_force_n": "N", "joint_pos_rad": "rad", "faults": "names"}
    command_units = {"joint_ref_rad": "rad"}

    def encode_frame(self, frame: SensorFrame) -> dict[str, Any]:
        return {"time_s": frame.time_s, "fingertip_force_n": frame.fingertip_force_n,
                "joint_pos_rad": frame.joint_pos_rad, "faults": ",".join(frame.faults)}

    def decode_frame(self, fields: Mapping[str, Any]) -> SensorFrame:
        faults = str(fields["faults"])
        return SensorFrame(time_s=float(fields["time_s"]), fingertip_force_n=fields["fingertip_force_n"],
                           joint_pos_rad=fields["joint_pos_rad"],
                           faults=tuple(faults.split(",")) if faults else ())

    def encode_command(self, command: HandCommand) -> dict[str, Any]:
        return {"joint_ref_rad": command.joint_ref_rad}

    def decode_command(self, fields: Mapping[str, Any]) -> HandCommand:
        return HandCommand(fields["joint_ref_rad"])


AR10_CODEC = Ar10StreamCodec()


def device_constants(plant: Any) -> dict[str, Any]:
    """The plant constants a replay needs (joint and actuator ranges), as JSON."""
    return {"joints": list(AR10_JOINTS), "joint_low_rad": plant.joint_low.tolist(),
            "joint_high_rad": plant.joint_high.tolist(),
            "ctrl_low_rad": getattr(plant, "ctrl_low", plant.joint_low).tolist(),
            "ctrl_high_rad": getattr(plant, "ctrl_high", plant.joint_high).tolist()}


def ar10_stream_writer(path: str | Path | None, plant: Any, provenance: Mapping[str, Any]) -> StreamWriter:
    """A `StreamWriter` for one AR10 run on `plant` (`path=None`: in memory only)."""
    return StreamWriter(path, AR10_CODEC, plant.control_dt_s, AR10_SIGNAL_UNITS,
                        device=device_constants(plant), provenance=provenance)


def task_provenance(object_name: str, user: str, controller: str, seed: int | None, params: Any,
                    backend: str) -> dict[str, Any]:
    """What an AR10 stream's ``provenance`` holds: enough to rerun the protocol."""
    return {"backend": backend, "object": object_name, "user": user, "controller": controller,
            "seed": seed, "params": {k: list(v) if isinstance(v, tuple) else v
                                     for k, v in asdict(params).items()}}


class Ar10ReplayPlant(ReplayPlant[SensorFrame, HandCommand]):
    """An `Ar10Plant` that replays a recorded AR10 stream (this module imports no MuJoCo).

    `apply` clamps to the recorded actuator ranges as the hand did, so the commands it
    returns compare with the recorded applied ones; `release_object_support` is logged
    in `events` (a recording cannot move the support). `recorded_signal("sigma_input")`
    is the recorded person's input of the current tick (see `RecordedPerson`).
    """

    def __init__(self, stream: RecordedStream) -> None:
        super().__init__(stream, AR10_CODEC)
        device = stream.meta.get("device") or {}
        try:
            self.joint_low = np.array(device["joint_low_rad"], dtype=np.float64)
            self.joint_high = np.array(device["joint_high_rad"], dtype=np.float64)
            self.ctrl_low = np.array(device["ctrl_low_rad"], dtype=np.float64)
            self.ctrl_high = np.array(device["ctrl_high_rad"], dtype=np.float64)
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{stream.path}: device metadata lacks the joint ranges ({exc})") from None
        for name in ("fingertip_force_n", "joint_pos_rad", "time_s", "faults"):
            if name not in stream.frames:
                raise ConfigError(f"{stream.path}: not an AR10 stream (no frame field {name!r})")
        missing = sorted(set(AR10_SIGNAL_UNITS) - set(stream.signals))
        if missing:
            raise ConfigError(f"{stream.path}: the AR10 loop signals {', '.join(missing)} are missing")
        self.events: list[tuple[int, str]] = []

    @classmethod
    def from_file(cls, path: str | Path) -> "Ar10ReplayPlant":
        return cls(read_stream(path, system="ar10"))

    @property
    def protocol(self) -> dict[str, Any]:
        """The recorded run's provenance (object, user, controller, seed, params)."""
        return dict(self.stream.meta.get("provenance") or {})

    def reset(self, seed: int | None = None) -> SensorFrame:
        self.events = []
        return super().reset(seed)

    def apply(self, command: HandCommand) -> HandCommand:
        applied = HandCommand(np.minimum(np.maximum(command.joint_ref_rad, self.ctrl_low), self.ctrl_high))
        return super().apply(applied)

    def release_object_support(self) -> None:
        self.events.append((self.tick, "release_object_support"))


class RecordedPerson:
    """The recorded person of a replayed AR10 run: the same calls as `SimulatedPerson`.

    A recording cannot react, so `step` returns the recorded sigma_input of the plant's
    current tick whatever it is shown, and `last_signals` the recorded cue.
    """

    def __init__(self, plant: Ar10ReplayPlant) -> None:
        self.plant = plant

    def calibrate(self) -> None:
        """Nothing to calibrate: the recording's myocontrol was calibrated when it was made."""

    def step(self, force_ref_n: float, thumb_force_n: float, time_s: float) -> float:
        return float(self.plant.recorded_signal("sigma_input"))

    def last_signals(self) -> dict[str, float]:
        return {"nu": float(self.plant.recorded_signal("vibration")),
                "cue": float(self.plant.recorded_signal("cue"))}
