"""Typed specs of the glove bench's trial kinds; each prints to, and parses from, the string
stored in `Trial.controller` (results files, ``--resume`` and the golden keys use them).

    "predict_hust"   HustPrediction     Sec. III-A on the synthetic HUST-like set (Table I)
    "predict_glove"  GlovePrediction    Sec. III-B on MuJoCo glove recordings (Fig. 11)
    "assisted"       AssistSpec(True)   Eq. 22 with w = P(predicted grasp), K = 2.5
    "unassisted"     AssistSpec(False)  w = 0, K = 1: a glove that follows the finger
    "assisted:K"     AssistSpec(True, K)   the same with another amplification K of u_u
    "unassisted:K"   AssistSpec(False, K)  (e.g. "unassisted:2.5": K = 2.5 without prediction)
    "rl", "rl:DIR"   PolicyAssistSpec   a policy of `hapticsim train rl` commands the motors
"""

from __future__ import annotations

import math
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
    """One reach of an impaired wearer with the Eq. 22 assist (``assisted``: w = P(predicted
    grasp)) or without the prediction's authority (w = 0). ``gain``: K of u_u (None: the
    default, 2.5 assisted, 1 unassisted, a transparent glove)."""

    assisted: bool
    gain: float | None = None

    def __post_init__(self) -> None:
        if self.gain is not None and not (isinstance(self.gain, (int, float)) and math.isfinite(self.gain)
                                          and 0.0 < self.gain <= 10.0):
            raise ConfigError(f"assist gain K must be within 0..10, got {self.gain!r}")

    @property
    def amplification(self) -> float:
        if self.gain is not None:
            return float(self.gain)
        return 2.5 if self.assisted else 1.0

    def __str__(self) -> str:
        mode = "assisted" if self.assisted else "unassisted"
        return mode if self.gain is None else f"{mode}:{self.gain:g}"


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
    mode, sep, gain = text.partition(":")
    if sep and mode in ASSIST_MODES:
        try:
            value = float(gain)
        except ValueError:
            raise ConfigError(f"bad assist gain {gain!r} in {text!r}; expected {mode}:K with a number K") from None
        return AssistSpec(mode == "assisted", value)
    try:
        return SPECS[text]
    except KeyError:
        raise ConfigError(f"unknown glove bench trial kind {text!r}; valid: {', '.join(SPECS)}, "
                          "assisted:K, unassisted:K, rl, rl:DIR") from None


def parse_assist_mode(text: str) -> AssistSpec:
    """An assist mode (``assisted``, ``unassisted``, ``assisted:K``, ``unassisted:K``)."""
    spec = parse_trial_spec(text)
    if not isinstance(spec, AssistSpec):
        raise ConfigError(f"unknown assist mode {text!r}; valid: {', '.join(ASSIST_MODES)}, assisted:K, unassisted:K")
    return spec
