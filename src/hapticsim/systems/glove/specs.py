"""Typed specs of the glove bench's trial kinds; each prints to, and parses from, the string
stored in `Trial.controller` (results files, ``--resume`` and the golden keys use them).

    "predict_hust"   HustPrediction     Sec. III-A on the synthetic HUST-like set (Table I)
    "predict_glove"  GlovePrediction    Sec. III-B on MuJoCo glove recordings (Fig. 11)
    "assisted"       AssistSpec(True)   Eq. 22 with w = P(predicted grasp), K = 2.5
    "unassisted"     AssistSpec(False)  w = 0, K = 1: a glove that follows the finger
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

from hapticsim.errors import ConfigError


@dataclass(frozen=True)
class HustPrediction:
    """Both predictors, leave-one-trial-out, on one subject of the synthetic HUST-like set."""

    def __str__(self) -> str:
        return "predict_hust"


@dataclass(frozen=True)
class GlovePrediction:
    """The trajectory predictor on one simulated subject's glove recordings."""

    def __str__(self) -> str:
        return "predict_glove"


@dataclass(frozen=True)
class AssistSpec:
    """One reach of an impaired wearer with the Eq. 22 assist (``assisted``) or a transparent
    glove. ``amplification``: K of u_u (2.5 assisted, 1 transparent)."""

    assisted: bool

    @property
    def amplification(self) -> float:
        return 2.5 if self.assisted else 1.0

    def __str__(self) -> str:
        return "assisted" if self.assisted else "unassisted"


GloveTrialSpec = Union[HustPrediction, GlovePrediction, AssistSpec]

#: Every spec, by the string it prints to.
SPECS: dict[str, GloveTrialSpec] = {str(s): s for s in (HustPrediction(), GlovePrediction(), AssistSpec(False),
                                                        AssistSpec(True))}  # fmt: skip
ASSIST_MODES: tuple[str, ...] = (str(AssistSpec(False)), str(AssistSpec(True)))


def parse_trial_spec(text: str) -> GloveTrialSpec:
    """The spec a `Trial.controller` string names; ConfigError listing the valid ones."""
    try:
        return SPECS[text]
    except KeyError:
        raise ConfigError(f"unknown glove bench trial kind {text!r}; valid: {', '.join(SPECS)}") from None
