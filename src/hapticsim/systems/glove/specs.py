"""Typed specs of the glove bench's trial kinds; each prints to, and parses from, the string
stored in `Trial.controller` (results files, ``--resume`` and the golden keys use them).

    "predict_hust"   HustPrediction     Sec. III-A on the synthetic HUST-like set (Table I)
    "predict_glove"  GlovePrediction    Sec. III-B on MuJoCo glove recordings (Fig. 11)
    "assisted"       AssistSpec(True)   Eq. 22 with w = P(predicted grasp), K = 2.5
    "unassisted"     AssistSpec(False)  w = 0, K = 1: a glove that follows the finger
    "rl", "rl:DIR"   PolicyAssistSpec   a policy of `hapticsim train rl` commands the motors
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


@dataclass(frozen=True)
class PolicyAssistSpec:
    """One reach like `AssistSpec`'s with a trained policy commanding the motors
    (`systems.glove.policy_assist`); ``policy``: its directory, None: the packaged one."""

    policy: str | None = None

    def __str__(self) -> str:
        return "rl" if self.policy is None else f"rl:{self.policy}"


GloveTrialSpec = Union[HustPrediction, GlovePrediction, AssistSpec, PolicyAssistSpec]

#: Every spec, by the string it prints to.
SPECS: dict[str, GloveTrialSpec] = {str(s): s for s in (HustPrediction(), GlovePrediction(), AssistSpec(False),
                                                        AssistSpec(True))}  # fmt: skip
ASSIST_MODES: tuple[str, ...] = (str(AssistSpec(False)), str(AssistSpec(True)))


def is_assist_trial(text: str | None) -> bool:
    """Whether a `Trial.controller` string is an assist-part trial (Eq. 22 modes or a policy)."""
    return text in ASSIST_MODES or (text is not None and (text == "rl" or text.startswith("rl:")))


def parse_trial_spec(text: str) -> GloveTrialSpec:
    """The spec a `Trial.controller` string names; ConfigError listing the valid ones."""
    if text == "rl" or (text.startswith("rl:") and len(text) > 3):
        return PolicyAssistSpec(text[3:] or None)
    try:
        return SPECS[text]
    except KeyError:
        raise ConfigError(f"unknown glove bench trial kind {text!r}; valid: {', '.join(SPECS)}, rl, rl:DIR") from None
