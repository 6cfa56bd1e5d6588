"""Finger runs as streams (`hapticsim.replay`): the codec, the loop signals, the replay plant.

A finger stream is one exploration (Algorithm 2 of the exploration paper): per 100 Hz
control tick the `FingerFrame` (time_s, force_n, torque_n_m, joint_pos_rad,
joint_vel_rad_s, faults), the applied `FingerCommand` (joint_ref_rad) and the loop
signals of `FINGER_SIGNAL_UNITS`. It starts at the plant's reset, so the approach
(joint 1 lowered until contact, Algorithm 2 line 4) is in it: those ticks have
``exploring = 0`` and NaN for everything the exploration law computes (no law runs
then). Each exploring tick holds the state the controller acted on (the ICS's F_N, |F_T|,
contact point and normal angle theta_N, sensed at the end of the previous tick) and what
it commanded (K, S_v, alpha, P_next of Table 2). ``device`` holds the joint ranges and the
references held after reset; ``provenance`` the protocol (object, F_d, force law and its
parameters, S_v source, seed), so a replay runs the same protocol on the recorded frames.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.replay import RecordedStream, ReplayPlant, StreamWriter, read_stream
from hapticsim.systems.finger.frames import FingerCommand, FingerFrame

#: Loop signals of one finger control tick and their units (see the module docstring).
FINGER_SIGNAL_UNITS: dict[str, str] = {
    "exploring": "1",  # 1 a tick of the exploration law, 0 an approach tick
    "target_force_n": "N",  # F_d
    "in_contact": "1",  # the ICS found a contact (1) or not (0)
    "normal_force_n": "N",  # F_N the ICS found (the controller's input)
    "tangential_force_n": "N",  # |F_T|
    "contact_tip_mm": "mm",  # (y_c, z_c) in {E} (2,)
    "contact_position_mm": "mm",  # P_now in {O} (2,)
    "normal_angle_rad": "rad",  # theta_N of Table 2
    "k": "1",  # correcting coefficient K (after the K limit)
    "step_mm": "mm",  # S_v (after the step range)
    "alpha_rad": "rad",  # the guiding force's angle (Table 2)
    "next_position_mm": "mm",  # P_next in {O} (2,)
}
#: What an approach tick records for the signals of the law and of the ICS (none ran).
_APPROACH_NAN = {"in_contact": np.nan, "normal_force_n": np.nan, "tangential_force_n": np.nan,
                 "contact_tip_mm": np.full(2, np.nan), "contact_position_mm": np.full(2, np.nan),
                 "normal_angle_rad": np.nan, "k": np.nan, "step_mm": np.nan, "alpha_rad": np.nan,
                 "next_position_mm": np.full(2, np.nan)}


class FingerStreamCodec:
    """`hapticsim.replay.StreamCodec` for `FingerFrame` and `FingerCommand`."""

    system = "finger"
    frame_units = {"time_s": "s", "force_n": "N", "torque_n_m": "N m", "joint_pos_rad": "rad",
                   "joint_vel_rad_s": "rad/s", "faults": "names"}
    command_units = {"joint_ref_rad": "rad"}

    def encode_frame(self, frame: FingerFrame) -> dict[str, Any]:
        return {"time_s": frame.time_s, "force_n": frame.force_n, "torque_n_m": frame.torque_n_m,
                "joint_pos_rad": frame.joint_pos_rad, "joint_vel_rad_s": frame.joint_vel_rad_s,
                "faults": ",".join(frame.faults)}

    def decode_frame(self, fields: Mapping[str, Any]) -> FingerFrame:
        faults = str(fields["faults"])
        return FingerFrame(time_s=float(fields["time_s"]), force_n=fields["force_n"],
                           torque_n_m=fields["torque_n_m"], joint_pos_rad=fields["joint_pos_rad"],
                           joint_vel_rad_s=fields["joint_vel_rad_s"],
                           faults=tuple(faults.split(",")) if faults else ())

    def encode_command(self, command: FingerCommand) -> dict[str, Any]:
        return {"joint_ref_rad": command.joint_ref_rad}

    def decode_command(self, fields: Mapping[str, Any]) -> FingerCommand:
        return FingerCommand(fields["joint_ref_rad"])


FINGER_CODEC = FingerStreamCodec()


def approach_signals(target_force_n: float) -> dict[str, Any]:
    """The signals of an approach tick: F_d, ``exploring = 0``, NaN for the rest."""
    return {"exploring": 0.0, "target_force_n": float(target_force_n), **_APPROACH_NAN}


def device_constants(plant: Any) -> dict[str, Any]:
    """The plant constants a replay needs (joint ranges, references after reset), as JSON."""
    device = {"joints": ["theta_1", "theta_2"], "joint_low_rad": np.asarray(plant.joint_low).tolist(),
              "joint_high_rad": np.asarray(plant.joint_high).tolist(),
              "start_joint_ref_rad": plant.command.joint_ref_rad.tolist()}
    for name in ("servo_params", "sensor_params"):  # documentation of a simulated finger
        params = getattr(plant, name, None)
        if params is not None:
            device[name.removesuffix("_params")] = dict(vars(params))
    return device


def finger_stream_writer(path: str | Path | None, plant: Any, provenance: Mapping[str, Any]) -> StreamWriter:
    """A `StreamWriter` for one exploration on `plant` (`path=None`: in memory only);
    call it after the plant's reset (the device constants hold the references it holds)."""
    return StreamWriter(path, FINGER_CODEC, plant.control_dt_s, FINGER_SIGNAL_UNITS,
                        device=device_constants(plant), provenance=provenance)


class FingerReplayPlant(ReplayPlant[FingerFrame, FingerCommand]):
    """A `FingerPlant` that replays a recorded finger stream (this module imports no MuJoCo).

    `apply` clips to the recorded joint ranges as the finger did (`np.clip`), so the
    commands it returns compare with the recorded applied ones; `command` is the
    reference held (after reset: the recorded start references). `truth` is None.
    """

    def __init__(self, stream: RecordedStream) -> None:
        super().__init__(stream, FINGER_CODEC)
        device = stream.meta.get("device") or {}
        try:
            self.joint_low = np.array(device["joint_low_rad"], dtype=np.float64)
            self.joint_high = np.array(device["joint_high_rad"], dtype=np.float64)
            self._start = FingerCommand(np.array(device["start_joint_ref_rad"], dtype=np.float64))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{stream.path}: device metadata lacks the finger's joint ranges ({exc})") from None
        for name in FINGER_CODEC.frame_units:
            if name not in stream.frames:
                raise ConfigError(f"{stream.path}: not a finger stream (no frame field {name!r})")
        missing = sorted(set(FINGER_SIGNAL_UNITS) - set(stream.signals))
        if missing:
            raise ConfigError(f"{stream.path}: the finger loop signals {', '.join(missing)} are missing")
        self._held = self._start

    @classmethod
    def from_file(cls, path: str | Path) -> "FingerReplayPlant":
        return cls(read_stream(path, system="finger"))

    @property
    def protocol(self) -> dict[str, Any]:
        """The recorded run's provenance (object, F_d, law, S_v source, seed, ...)."""
        return dict(self.stream.meta.get("provenance") or {})

    @property
    def setup(self) -> dict[str, Any]:
        """The recorded exploration's setup (`protocol.ExplorationSetup` fields)."""
        setup = self.protocol.get("setup")
        if not isinstance(setup, dict):
            raise ConfigError(f"{self.stream.path}: provenance lacks the exploration's setup")
        return dict(setup)

    @property
    def object_name(self) -> str | None:
        return (self.protocol.get("setup") or {}).get("object")

    @property
    def command(self) -> FingerCommand:
        return self._held

    def reset(self, seed: int | None = None) -> FingerFrame:
        self._held = self._start
        return super().reset(seed)

    def apply(self, command: FingerCommand) -> FingerCommand:
        self._held = FingerCommand(np.clip(command.joint_ref_rad, self.joint_low, self.joint_high))
        return super().apply(self._held)
