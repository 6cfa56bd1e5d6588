"""The glove's one control loop: predict -> assist -> plant, once per control tick.

One tick (Sec. IV of the grasp-prediction paper, Eq. 22):

    frame_k --predictor (Eq. 14-17)--> P(grasp), k* --assist (Eq. 22)--> u --plant.apply--> sent
            --plant.step--> frame_k+1 --predictor--> ...

The predictor reads every new frame (its potentiometer sample); the assist blends
u = w u_p + (1 - w) u_u with u_p toward the predicted grasp's MCP targets and w = P(k*) (or
w = 0 without prediction authority: a glove that only follows its wearer). A caller may give
the tick's command instead (an RL agent, a recording's fixed motors), and the loop still
predicts. Only frames and commands cross the seam, so the loop runs on any
`Plant[GloveFrame, GloveCommand]`; the env, the bench and the glove experiment all use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hapticsim.controllers.assist import AssistCommand, ShiftingAuthorityAssist
from hapticsim.errors import ConfigError
from hapticsim.human.wearer import glove_mcp_target_rad
from hapticsim.plant import Plant
from hapticsim.systems.glove.frames import GloveCommand, GloveFrame
from hapticsim.systems.glove.predictor import GlovePredictor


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
    """

    def __init__(self, plant: Plant[GloveFrame, GloveCommand], predictor: GlovePredictor | None = None,
                 assist: ShiftingAuthorityAssist | None = None, prediction_authority: bool = True) -> None:
        self.plant = plant
        self.predictor = predictor
        self.assist = assist
        self.prediction_authority = bool(prediction_authority)
        self._targets_rad = (None if predictor is None
                             else np.stack([glove_mcp_target_rad(g) for g in predictor.grasps]))  # fmt: skip
        self.frame: GloveFrame | None = None
        self.probabilities: np.ndarray | None = None

    def reset(self, seed: int | None = None) -> GloveFrame:
        """Reset the plant, the predictor and the assist; the predictor reads the first frame."""
        frame = self.plant.reset(seed)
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
        if command is None:
            blend = self.assist_command()
            command, w = GloveCommand(blend.u), blend.w
        applied = self.plant.apply(command)
        frame = self.plant.step()
        self._observe(frame)
        return GloveTick(frame=frame, applied=applied, w=w, predicted=predicted)

    def _observe(self, frame: GloveFrame) -> None:
        self.frame = frame
        if self.predictor is not None:
            _, self.probabilities = self.predictor.update(frame.pot_sample_time_s, np.degrees(frame.mcp_rad))
