"""Typed controller specs of the finger bench, each printed as its `Trial.controller` text.

A trial's controller field stays a string (results files, `--resume` and the golden keys
keep their text); the trial function parses it once with `parse_controller` and
dispatches on the spec's type:

| text | spec | bench part |
|---|---|---|
| ``none`` | `NoController()` | fidelity (the simulator alone) |
| ``fuzzy-adaptive`` / ``fuzzy-fixed`` | `FuzzySession(adaptive)` | table4 / adaptive (Algorithm 3 on / off) |
| ``fuzzy`` / ``pid`` / ``pid:kp/ki/kd`` | `ForceLawSpec(law, gains)` | fig5 (Sec. 3.4 / Fig. 5) |
| ``rl`` / ``rl:DIR`` | `ForceLawSpec("rl", policy=DIR)` | fig5 (a learned law, `hapticsim train rl`) |
| ``open-loop`` / ``velocity-pid`` | `VelocityMode(closed_loop)` | table6 (fixed S_v / Algorithm 1) |

`str(parse_controller(text)) == text` for every canonical text (gains printed with
``:g``, as the bench writes them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

from hapticsim.controllers.pid import PidGains
from hapticsim.errors import ConfigError

__all__ = ["NoController", "FuzzySession", "ForceLawSpec", "VelocityMode", "ControllerSpec", "parse_controller",
           "parse_force_law", "FORCE_LAW_HELP"]

FORCE_LAW_HELP = "fuzzy | pid | pid:kp/ki/kd (three numbers >= 0, e.g. pid:4/4/0.02) | rl | rl:DIR"


@dataclass(frozen=True)
class NoController:
    """No controller: the simulator's own sliding fidelity."""

    def __str__(self) -> str:
        return "none"


@dataclass(frozen=True)
class FuzzySession:
    """Sec. 4.2's session of explorations with the Mamdani FIS; `adaptive`: Algorithm 3 on."""

    adaptive: bool = True

    def __str__(self) -> str:
        return "fuzzy-adaptive" if self.adaptive else "fuzzy-fixed"


@dataclass(frozen=True)
class ForceLawSpec:
    """The force law giving K (Sec. 3.4): "fuzzy" (Mamdani FIS), "pid" with `gains`
    (None: `PidForceLaw`'s defaults), or "rl" with `policy` (a policy directory; None: the
    packaged one)."""

    law: str = "fuzzy"
    gains: PidGains | None = None
    policy: str | None = None

    def __post_init__(self) -> None:
        if self.law not in ("fuzzy", "pid", "rl"):
            raise ConfigError(f"unknown force law {self.law!r}; valid: {FORCE_LAW_HELP}")
        if self.law != "pid" and self.gains is not None:
            raise ConfigError(f"the {self.law} force law takes no PID gains")
        if self.law != "rl" and self.policy is not None:
            raise ConfigError(f"the {self.law} force law takes no policy")

    def __str__(self) -> str:
        if self.law == "rl":
            return "rl" if self.policy is None else f"rl:{self.policy}"
        if self.gains is None:
            return self.law
        g = self.gains
        return f"pid:{g.kp:g}/{g.ki:g}/{g.kd:g}"


@dataclass(frozen=True)
class VelocityMode:
    """Where S_v comes from (Sec. 3.5): fixed (open loop) or the velocity PID of Algorithm 1."""

    closed_loop: bool = False

    def __str__(self) -> str:
        return "velocity-pid" if self.closed_loop else "open-loop"


ControllerSpec = Union[NoController, FuzzySession, ForceLawSpec, VelocityMode]

_FIXED: dict[str, ControllerSpec] = {str(s): s for s in (
    NoController(), FuzzySession(True), FuzzySession(False), ForceLawSpec("fuzzy"), ForceLawSpec("pid"),
    ForceLawSpec("rl"), VelocityMode(False), VelocityMode(True))}


def parse_force_law(text: str) -> ForceLawSpec:
    """``fuzzy``, ``pid`` or ``pid:kp/ki/kd``; ConfigError naming the valid forms."""
    law, sep, gains = text.strip().partition(":")
    if not sep:
        return ForceLawSpec(law)
    if law == "rl" and gains:
        return ForceLawSpec("rl", policy=gains)
    if law != "pid":
        raise ConfigError(f"bad force law {text!r}; valid: {FORCE_LAW_HELP}")
    try:
        values = [float(x) for x in gains.split("/")]
        if len(values) != 3:
            raise ValueError
        return ForceLawSpec("pid", PidGains(*values))
    except (TypeError, ValueError):
        raise ConfigError(f"bad PID gain set {gains!r}; expected kp/ki/kd, three numbers >= 0") from None


def parse_controller(text: str) -> ControllerSpec:
    """The spec of a finger trial's controller text (see the module docstring)."""
    if text in _FIXED:
        return _FIXED[text]
    if text.startswith(("pid:", "rl:")):
        return parse_force_law(text)
    raise ConfigError(f"unknown finger controller {text!r}; valid: {', '.join(_FIXED)}, pid:kp/ki/kd, rl:DIR")
