"""Who answers GLISp's question "was round 2 better, equal or worse?" (Eq. 17).

`PreferenceSource.compare(x_a, x_b)` returns pi(x_a, x_b) of Eq. 17 of the AR10 paper:
1 if round 2 (parameters x_b) was better than round 1 (x_a), 0 if equal, -1 if worse.

- `SimulatedUserPreference` runs both rounds through a given cost function (for the
  AR10, `hapticsim.systems.ar10.tuning.Ar10RoundCost`: one simulated round each) and
  judges the costs like a person would: a just-noticeable difference for "equal" and
  probit (Thurstone) noise on the order.
- `InteractivePreference` asks a person at the terminal; the input and output
  functions are injectable, so a GUI can stand in for them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
from scipy.special import ndtr

from hapticsim.human import user_preset

__all__ = [
    "PreferenceSource",
    "probit_preference",
    "SimulatedUserPreference",
    "InteractivePreference",
    "PREFERENCE_ANSWERS",
]

#: Answers of the interactive prompt and their value pi of Eq. 17.
PREFERENCE_ANSWERS: dict[str, int] = {"b": 1, "better": 1, "e": 0, "equal": 0, "w": -1, "worse": -1}


@runtime_checkable
class PreferenceSource(Protocol):
    """Anything that can compare two parameter vectors as in Eq. 17."""

    def compare(self, x_a: np.ndarray, x_b: np.ndarray) -> int:
        """pi(x_a, x_b): 1 if x_b (round 2) is better than x_a (round 1), 0 equal, -1 worse."""
        ...


def probit_preference(cost_a: float, cost_b: float, noise_rel: float, jnd_rel: float,
                      rng: np.random.Generator | None) -> int:
    """A person's judgment of two rounds with costs cost_a, cost_b (lower is better).

    Equal when |cost_a - cost_b| <= jnd_rel J_ref (a Weber-like just-noticeable
    difference), otherwise "b better" with probability
    P = Phi((cost_a - cost_b) / (noise_rel J_ref)) (Thurstone case V, probit), with
    J_ref = (cost_a + cost_b) / 2 the mean of the two judged values. noise_rel = 0
    gives the noiseless judge. Both are ASSUMPTIONS (FACTS section 6: a 19 % Weber
    fraction for haptic viscosity, no study of controller-tuning preferences).
    """
    if not (math.isfinite(cost_a) and math.isfinite(cost_b)):
        raise ValueError(f"costs must be finite, got {cost_a}, {cost_b}")
    if noise_rel < 0 or jnd_rel < 0:
        raise ValueError(f"noise_rel and jnd_rel must be >= 0, got {noise_rel}, {jnd_rel}")
    difference = cost_a - cost_b  # > 0: b is better
    reference = 0.5 * (abs(cost_a) + abs(cost_b))
    if abs(difference) <= jnd_rel * reference:
        return 0
    if noise_rel == 0 or reference == 0:
        return 1 if difference > 0 else -1
    if rng is None:
        raise ValueError("a noisy judgment (noise_rel > 0) needs an rng")
    p_b_better = float(ndtr(difference / (noise_rel * reference)))
    return 1 if rng.uniform() < p_b_better else -1


class SimulatedUserPreference:
    """A simulated person who runs both rounds and prefers the lower cost.

    Each comparison k runs round 1 (x_a) and round 2 (x_b) with the same trial seed,
    derived from (seed, k), so both rounds meet the same person noise and the pair
    differs only by the parameters; the next pair uses a new seed. The judgment is
    `probit_preference` with the person's `preference_noise_rel` as both the JND and
    the probit SD unless given (0.19 "typical", 0.34 "elderly"/"novice": ASSUMPTION).

    Args:
        evaluate: cost(x, trial_seed) -> float, lower is better (e.g. one AR10 round,
            `hapticsim.systems.ar10.tuning.Ar10RoundCost`).
        seed: base seed of the trial seeds and of the judgment noise.
        user: preset whose `preference_noise_rel` sets the defaults.
        noise_rel, jnd_rel: override the probit SD and the JND (relative to J_ref).
    """

    def __init__(self, evaluate: Callable[[np.ndarray, int], float], seed: int = 0,
                 user: str = "typical", noise_rel: float | None = None, jnd_rel: float | None = None) -> None:
        weber = user_preset(user).preference_noise_rel
        self.evaluate = evaluate
        self.seed = int(seed)
        self.noise_rel = weber if noise_rel is None else float(noise_rel)
        self.jnd_rel = weber if jnd_rel is None else float(jnd_rel)
        if self.noise_rel < 0 or self.jnd_rel < 0:
            raise ValueError(f"noise_rel and jnd_rel must be >= 0, got {self.noise_rel}, {self.jnd_rel}")
        self.comparisons = 0
        #: (cost_a, cost_b) of the latest comparison.
        self.last_costs: tuple[float, float] | None = None

    def trial_seed(self, k: int) -> int:
        """Trial seed of comparison k (both rounds)."""
        return int(np.random.SeedSequence([self.seed, k, 1]).generate_state(1)[0])

    def compare(self, x_a: np.ndarray, x_b: np.ndarray) -> int:
        k = self.comparisons
        trial_seed = self.trial_seed(k)
        cost_a = float(self.evaluate(np.asarray(x_a, dtype=np.float64), trial_seed))
        cost_b = float(self.evaluate(np.asarray(x_b, dtype=np.float64), trial_seed))
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, k, 2]))
        answer = probit_preference(cost_a, cost_b, self.noise_rel, self.jnd_rel, rng)
        self.comparisons = k + 1
        self.last_costs = (cost_a, cost_b)
        return answer

    def state_dict(self) -> dict[str, Any]:
        """What a saved session needs to continue the same sequence of trials."""
        return {"comparisons": self.comparisons, "seed": self.seed, "noise_rel": self.noise_rel,
                "jnd_rel": self.jnd_rel}

    def load_state(self, state: dict[str, Any]) -> None:
        self.comparisons = int(state.get("comparisons", 0))


class InteractivePreference:
    """A person at the terminal answers "Was round 2 better, equal or worse? [b/e/w]".

    Args:
        input_fn: reads one answer given the prompt (None: the built-in `input`).
        output_fn: shows a line (None: `print`).
        present: optional `present(x_a, x_b) -> str` shown before the question, e.g.
            runs both rounds and summarises them; a GUI would show plots instead.
        max_attempts: bad answers tolerated before giving up (ValueError).
    """

    PROMPT = "Was round 2 better, equal or worse? [b/e/w] "

    def __init__(self, input_fn: Callable[[str], str] | None = None, output_fn: Callable[[str], None] | None = None,
                 present: Callable[[np.ndarray, np.ndarray], str] | None = None, max_attempts: int = 20) -> None:
        self.input_fn = input_fn
        self.output_fn = output_fn
        self.present = present
        self.max_attempts = max_attempts
        self.comparisons = 0

    def compare(self, x_a: np.ndarray, x_b: np.ndarray) -> int:
        read = self.input_fn if self.input_fn is not None else input
        show = self.output_fn if self.output_fn is not None else print
        if self.present is not None:
            text = self.present(np.asarray(x_a), np.asarray(x_b))
            if text:
                show(text)
        for _ in range(self.max_attempts):
            answer = read(self.PROMPT).strip().lower()
            if answer in PREFERENCE_ANSWERS:
                self.comparisons += 1
                return PREFERENCE_ANSWERS[answer]
            show(f"please answer b (better), e (equal) or w (worse), not {answer!r}")
        raise ValueError(f"no valid answer (b/e/w) after {self.max_attempts} attempts")

    def state_dict(self) -> dict[str, Any]:
        return {"comparisons": self.comparisons}

    def load_state(self, state: dict[str, Any]) -> None:
        self.comparisons = int(state.get("comparisons", 0))
