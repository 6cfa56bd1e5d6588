"""The glove's one control loop: predict -> assist -> plant, once per control tick.

One tick (Sec. IV of the grasp-prediction paper, Eq. 22):

    frame_k --predictor (Eq. 14-17)--> P(grasp), k* --assist (Eq. 22)--> u --plant.apply--> sent
            --plant.step--> frame_k+1 --predictor--> ...

The predictor reads every new frame (its potentiometer sample); the assist blends
u = w u_p + (1 - w) u_u with u_p toward the predicted grasp's MCP targets and w = P(k*) (or
w = 0 without prediction authority: a glove that only follows its wearer). A caller may give
the tick's command instead (an RL agent, a recording's fixed motors), and the loop still
predicts. Only frames and commands cross the seam, so the loop runs on any
`Plant[GloveFrame, GloveCommand]` (a replayed recording too: `stream.GloveReplayPlant`);
the env, the bench and the glove experiment all use it. With `stream_out` (or
`keep_stream`) set, each episode's stream of (frame, applied command, loop signals) from
reset is recorded (`systems.glove.stream`, `hapticsim.replay`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.controllers.assist import AssistCommand, ShiftingAuthorityAssist
from hapticsim.errors import ConfigError
from hapticsim.human.wearer import glove_mcp_target_rad
from hapticsim.plant import Plant
from hapticsim.replay import StreamWriter
from hapticsim.systems.glove.frames import GLOVE_DIGITS, GloveCommand, GloveFrame
from hapticsim.systems.glove.predictor import GlovePredictor
from hapticsim.systems.glove.stream import glove_stream_writer

_NO_TARGET = np.full(len(GLOVE_DIGITS), np.nan)
_NO_TARGET.setflags(write=False)


@dataclass(frozen=True)
class GloveTick:
    """What one control tick did.

    Attributes:
        frame: the frame read at the end of the tick.
        applied: the command sent during it (after the plant's clamping).
        w: Eq. 22 authority of the prediction in that command (0 for a given command).
        predicted: index into the predictor's grasps of the prediction the command used
            (-1 without a predictor).
    """

    frame: GloveFrame
    applied: GloveCommand
    w: float
    predicted: int


class GloveAssistLoop:
    """Owns the plant, the optional predictor and the optional Eq. 22 assist of one glove.

    Args:
        plant: any `Plant[GloveFrame, GloveCommand]`.
        predictor: streaming grasp predictor (None: no prediction).
        assist: the Eq. 22 controller (None: every `step` must be given its command).
        prediction_authority: w = P(predicted grasp) (True) or w = 0 (a transparent glove).
        stream_out: write each episode's stream to this .npz (may be changed between
            episodes; `close_stream` writes it).
        keep_stream: record each episode's stream in memory (`finished_stream`) even
            without `stream_out` (a replay compares it with its recording).

    Set before `reset`: `provenance` (a JSON-serialisable dict for the stream's metadata:
    what protocol runs). Set before the first `step`: `target_rad`, the MCP targets of the
    grasp the wearer was asked to make (recorded per tick; None: unknown, NaN).
    """

    def __init__(self, plant: Plant[GloveFrame, GloveCommand], predictor: GlovePredictor | None = None,
                 assist: ShiftingAuthorityAssist | None = None, prediction_authority: bool = True,
                 stream_out: str | Path | None = None, keep_stream: bool = False) -> None:
        self.plant = plant
        self.stream_out = stream_out
        self.keep_stream = keep_stream
        self.provenance: dict[str, Any] = {}
        self.target_rad: np.ndarray | None = None
        self.stream: StreamWriter | None = None
        self.finished_stream: StreamWriter | None = None
        self.predictor = predictor
        self.assist = assist
        self.prediction_authority = bool(prediction_authority)
        self._targets_rad = (None if predictor is None
                             else np.stack([glove_mcp_target_rad(g) for g in predictor.grasps]))  # fmt: skip
        self.frame: GloveFrame | None = None
        self.probabilities: np.ndarray | None = None

    def reset(self, seed: int | None = None) -> GloveFrame:
        """Reset the plant, the predictor and the assist; the predictor reads the first frame."""
        self.close_stream()
        frame = self.plant.reset(seed)
        if self.stream_out is not None or self.keep_stream:
            grasps = () if self.predictor is None else self.predictor.grasps
            self.stream = glove_stream_writer(self.stream_out, self.plant, grasps, self.provenance)
            self.stream.start(frame)
        if self.predictor is not None:
            self.predictor.reset()
        if self.assist is not None:
            self.assist.reset()
        self._observe(frame)
        return frame

    @property
    def predicted(self) -> int:
        """Index of the most probable grasp now (-1 without a predictor)."""
        return -1 if self.probabilities is None else int(np.argmax(self.probabilities))

    @property
    def predicted_target_rad(self) -> np.ndarray | None:
        """MCP targets [rad] of the most probable grasp now (None without a predictor)."""
        return None if self._targets_rad is None else self._targets_rad[self.predicted]

    def assist_command(self) -> AssistCommand:
        """Eq. 22 on the current frame and prediction (advances the assist's filter)."""
        if self.assist is None:
            raise ConfigError("this GloveAssistLoop has no assist: give step() a command")
        k = self.predicted
        w = float(self.probabilities[k]) if self.prediction_authority and k >= 0 else 0.0
        return self.assist.command(self.frame.motor_rad, self.frame.sea_rad, self.predicted_target_rad, w)

    def step(self, command: GloveCommand | None = None) -> GloveTick:
        """One tick: ``command`` (None: the assist's Eq. 22 command) -> plant -> predictor."""
        if self.frame is None:
            raise RuntimeError("GloveAssistLoop.step() before reset()")
        predicted, w = self.predicted, 0.0
        probabilities, target = self.probabilities, self.predicted_target_rad
        blend = None
        if command is None:
            blend = self.assist_command()
            command, w = GloveCommand(blend.u), blend.w
        applied = self.plant.apply(command)
        frame = self.plant.step()
        if self.stream is not None:
            self.stream.tick(applied, frame, w=w, predicted=float(predicted),
                             probability=np.nan if probabilities is None else float(probabilities[predicted]),
                             probabilities=np.zeros(0) if probabilities is None else probabilities,
                             u_p_rad=_NO_TARGET if blend is None else blend.u_p,
                             u_u_rad=_NO_TARGET if blend is None else blend.u_u,
                             predicted_target_rad=_NO_TARGET if target is None else target,
                             target_rad=_NO_TARGET if self.target_rad is None else self.target_rad)
        self._observe(frame)
        return GloveTick(frame=frame, applied=applied, w=w, predicted=predicted)

    def close_stream(self, complete: bool = True) -> StreamWriter | None:
        """Write the episode's stream, if one is recorded (called by `reset` and at the
        caller's end; `complete=False` marks an interrupted run); return its writer,
        readable as `finished_stream` until the next episode's is closed."""
        stream, self.stream = self.stream, None
        if stream is not None:
            stream.close(complete=complete)
            self.finished_stream = stream
        return stream

    def _observe(self, frame: GloveFrame) -> None:
        self.frame = frame
        if self.predictor is not None:
            _, self.probabilities = self.predictor.update(frame.pot_sample_time_s, np.degrees(frame.mcp_rad))
