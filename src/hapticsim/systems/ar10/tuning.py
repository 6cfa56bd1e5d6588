"""GLISp tuning of the AR10's fuzzy controller (Sec. III-B, Phase 2 of Sec. V-A): the AR10 glue.

`hapticsim.tuning` is generic (GLISp, preference sources, resumable sessions); this
module supplies what is AR10-specific: the session's config (object, user, rounds), the
judged cost of one round (`Ar10RoundCost`: a simulated round of `hapticsim bench ar10`),
and the answerers of a session (the simulated user, or a person at the terminal who sees
both simulated rounds). The tuned parameters are the fuzzy controller's M (Eq. 16),
`FuzzyParams`, which ``hapticsim bench ar10 --controllers fuzzy:PATH`` loads.
"""

from __future__ import annotations

import json
import math
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.bench.runner import make_trials
from hapticsim.controllers.fuzzy import FuzzyParams
from hapticsim.errors import ConfigError
from hapticsim.human import USER_PRESETS
from hapticsim.systems.ar10.bench import run_ar10_trial
from hapticsim.systems.ar10.plant import AR10_OBJECTS
from hapticsim.systems.ar10.task import FINGER_REFERENCE_MODES
from hapticsim.tuning.preferences import InteractivePreference, SimulatedUserPreference
from hapticsim.tuning.session import GlispSession

__all__ = ["TuneGlispConfig", "Ar10RoundCost", "make_source", "start_session", "load_session"]


@dataclass(frozen=True)
class TuneGlispConfig:
    """What one AR10 tuning session runs (stored in the session file).

    Attributes:
        queries: experiments (preferences) in the session, 20 in the paper's example.
        object_name: AR10 object of every round.
        user: simulated user preset (sets the judgment noise, and the rounds' person).
        seed: base seed of the optimizer, of the rounds and of the judgment noise.
        duration_s: length of each round [s] (30 s in the paper).
        targets_n: force reference staircase [N].
        finger_reference: how index/middle errors are referenced (see bench ar10).
    """

    queries: int = 20
    object_name: str = "sphere"
    user: str = "typical"
    seed: int = 0
    duration_s: float = 30.0
    targets_n: tuple[float, ...] = (0.8, 1.0, 1.2)
    finger_reference: str = "thumb"

    def __post_init__(self) -> None:
        object.__setattr__(self, "targets_n", tuple(float(t) for t in self.targets_n))
        if not (isinstance(self.queries, int) and self.queries >= 1):
            raise ConfigError(f"--queries must be an integer >= 1, got {self.queries!r}")
        if self.object_name not in AR10_OBJECTS:
            raise ConfigError(f"unknown object {self.object_name!r}; valid: {', '.join(AR10_OBJECTS)}")
        if self.user not in USER_PRESETS:
            raise ConfigError(f"unknown user {self.user!r}; valid: {', '.join(USER_PRESETS)}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"--seed must be an integer >= 0, got {self.seed!r}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ConfigError(f"--duration must be > 0 s, got {self.duration_s}")
        if not self.targets_n or not all(math.isfinite(t) and t > 0 for t in self.targets_n):
            raise ConfigError(f"targets must be positive forces in N, got {list(self.targets_n)}")
        if self.finger_reference not in FINGER_REFERENCE_MODES:
            raise ConfigError(f"unknown finger reference {self.finger_reference!r}; "
                              f"valid: {', '.join(FINGER_REFERENCE_MODES)}")

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["targets_n"] = list(self.targets_n)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TuneGlispConfig:
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            raise ConfigError(f"unknown session config keys {sorted(unknown)}; valid: {sorted(valid)}")
        return cls(**data)

    def round_cost(self) -> Ar10RoundCost:
        return Ar10RoundCost(object_name=self.object_name, user=self.user, duration_s=self.duration_s,
                             targets_n=self.targets_n, finger_reference=self.finger_reference)


@dataclass(frozen=True)
class Ar10RoundCost:
    """The judged cost of one AR10 round: thumb-force RMSE [N] (Table II's metric).

    A round that drops the object costs ``rmse_n + drop_penalty_n``, so it is worse
    than any round that holds it (our choice: a person prefers holding the object).
    """

    object_name: str = "sphere"
    user: str = "typical"
    duration_s: float = 30.0
    targets_n: tuple[float, ...] = (0.8, 1.0, 1.2)
    finger_reference: str = "thumb"
    drop_penalty_n: float = 1.0

    def run(self, x: np.ndarray, seed: int) -> dict[str, float]:
        """Run one round with FuzzyParams.from_vector(x); returns the trial's metrics."""
        params = FuzzyParams.from_vector(np.asarray(x, dtype=np.float64))
        with tempfile.TemporaryDirectory(prefix="hapticsim_glisp_") as folder:
            path = Path(folder) / "fuzzy.json"
            path.write_text(json.dumps(params.to_dict()))
            case = {"object": self.object_name, "user": self.user, "finger_reference": self.finger_reference,
                    "targets": tuple(self.targets_n), "duration": self.duration_s}
            trial = make_trials("ar10", [f"fuzzy:{path}"], [case], [int(seed)])[0]
            return run_ar10_trial(trial, want_signals=False).metrics

    def cost(self, metrics: dict[str, float]) -> float:
        return float(metrics["rmse_n"] + (self.drop_penalty_n if metrics.get("dropped") else 0.0))

    def __call__(self, x: np.ndarray, seed: int) -> float:
        return self.cost(self.run(x, seed))


def start_session(config: TuneGlispConfig) -> GlispSession:
    """A new session over the fuzzy M, starting from the default FuzzyParams."""
    return GlispSession.start(config, FuzzyParams)


def load_session(path: str | Path) -> GlispSession:
    """An AR10 session saved by `GlispSession.save`."""
    return GlispSession.load(path, TuneGlispConfig, FuzzyParams)


class _RoundPresenter:
    """Runs both rounds of an interactive query in the simulator and summarises them
    (with `evaluate`, a stand-in cost replaces the AR10 rounds)."""

    def __init__(self, config: TuneGlispConfig, evaluate: Callable[[np.ndarray, int], float] | None = None) -> None:
        self.cost = config.round_cost()
        self.evaluate = evaluate
        self.seeds = SimulatedUserPreference(evaluate=self.cost, seed=config.seed, user=config.user)
        self.comparisons = 0
        self.last_costs: tuple[float, float] | None = None

    def _round(self, x: np.ndarray, seed: int) -> tuple[float, str]:
        if self.evaluate is not None:
            cost = float(self.evaluate(x, seed))
            return cost, f"cost {cost:.4f}"
        metrics = self.cost.run(x, seed)
        text = (f"RMSE {metrics['rmse_n']:.4f} N, overshoot {metrics['overshoot_n']:.3f} N, "
                f"time in band {metrics['time_in_band']:.0%}" + (", DROPPED" if metrics.get("dropped") else ""))
        return self.cost.cost(metrics), text

    def __call__(self, x_a: np.ndarray, x_b: np.ndarray) -> str:
        seed = self.seeds.trial_seed(self.comparisons)
        lines, costs = [], []
        for label, x in (("round 1 (best so far)", x_a), ("round 2 (new)", x_b)):
            cost, text = self._round(x, seed)
            costs.append(cost)
            lines.append(f"  {label}: {text}")
        self.comparisons += 1
        self.last_costs = (costs[0], costs[1])
        return "\n".join(lines)


class _InteractiveWithCosts:
    """InteractivePreference whose rounds are simulated; exposes their costs."""

    def __init__(self, config: TuneGlispConfig, evaluate=None, input_fn=None, output_fn=None) -> None:
        self.presenter = _RoundPresenter(config, evaluate)
        self.inner = InteractivePreference(input_fn, output_fn, present=self.presenter)

    @property
    def last_costs(self):
        return self.presenter.last_costs

    def compare(self, x_a: np.ndarray, x_b: np.ndarray) -> int:
        return self.inner.compare(x_a, x_b)

    def state_dict(self) -> dict[str, Any]:
        return {"comparisons": self.presenter.comparisons}

    def load_state(self, state: dict[str, Any]) -> None:
        self.presenter.comparisons = int(state.get("comparisons", 0))


def make_source(config: TuneGlispConfig, interactive: bool,
                evaluate: Callable[[np.ndarray, int], float] | None = None):
    """The answerer of a session: the simulated user, or the person at the terminal.

    `evaluate(x, seed)` replaces the simulated AR10 rounds (tests, synthetic problems).
    """
    if interactive:
        return _InteractiveWithCosts(config, evaluate)
    return SimulatedUserPreference(evaluate=evaluate or config.round_cost(), seed=config.seed, user=config.user)
