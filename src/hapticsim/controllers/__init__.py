"""Grasp-force controllers (gain schedulers of Eq. 9 of the AR10 paper) and the hand law.

`make_force_controller(spec, dt_s)` builds a `ForceController` from a short spec:
"heuristic", "fuzzy", "pid", "nn", "rl", or "<name>:PATH" for the names that load saved
parameters ("heuristic:PATH.json" holds HeuristicParams, "fuzzy:PATH.json" FuzzyParams,
"nn:PATH.npz" a trained network of Sec. IV; plain "nn" loads the packaged default model;
"rl:DIR" a policy directory of `hapticsim train rl`, plain "rl" the packaged one).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hapticsim.controllers.base import ForceController
from hapticsim.controllers.fuzzy import (
    DEFAULT_RULES,
    DF_LABELS,
    EF_LABELS,
    K_LABELS,
    FuzzyController,
    FuzzyParams,
    RateEstimator,
    SugenoFis,
    sugeno_gain,
)
from hapticsim.controllers.heuristic import HeuristicController, HeuristicParams, heuristic_gain
from hapticsim.controllers.nn import NnForceController, NnModel
from hapticsim.controllers.policy import AR10_ENV_ID, PolicyForceController, default_policy_dir
from hapticsim.controllers.pid import PidGains, PidGainScheduler, PidLaw, PidSigmaController
from hapticsim.validation import LoadError, Where, read_json, typed_fields
from hapticsim.controllers.synergy import (
    FINGER_JOINTS,
    JOINT_NAMES,
    SynergyHandLaw,
    SynergyParams,
    activation_direction,
    dead_zone,
    expand_finger_gains,
)

__all__ = [
    "ForceController",
    "HeuristicParams", "HeuristicController", "heuristic_gain",
    "FuzzyParams", "FuzzyController", "SugenoFis", "RateEstimator", "sugeno_gain",
    "EF_LABELS", "DF_LABELS", "K_LABELS", "DEFAULT_RULES",
    "PidGains", "PidLaw", "PidGainScheduler", "PidSigmaController",
    "NnModel", "NnForceController",
    "SynergyParams", "SynergyHandLaw", "JOINT_NAMES", "FINGER_JOINTS",
    "dead_zone", "activation_direction", "expand_finger_gains",
    "make_force_controller", "FORCE_CONTROLLERS",
]  # fmt: skip


@dataclass(frozen=True)
class _Entry:
    """How to build one registered controller, with or without a parameter file.

    A parameter file is JSON read by `params_from_dict`, or any format read by
    `params_from_file` (which then takes precedence); `file_hint` names it in messages.
    """

    build: Callable[[Any, float], ForceController]
    params_from_dict: Callable[[dict[str, Any]], Any] | None = None
    params_from_file: Callable[[Path], Any] | None = None
    file_hint: str = "PATH.json"

    @property
    def loads_files(self) -> bool:
        return self.params_from_dict is not None or self.params_from_file is not None


#: Registry of `make_force_controller` names.
FORCE_CONTROLLERS: dict[str, _Entry] = {
    "heuristic": _Entry(lambda p, dt: HeuristicController(p, dt), HeuristicParams.from_dict),
    "fuzzy": _Entry(lambda p, dt: FuzzyController(p, dt), FuzzyParams.from_dict),
    "pid": _Entry(lambda p, dt: PidSigmaController(dt_s=dt)),
    "pid_gains": _Entry(lambda p, dt: PidGainScheduler(dt_s=dt)),
    "nn": _Entry(lambda p, dt: NnForceController(p, dt), params_from_file=NnModel.load, file_hint="PATH.npz"),
    "rl": _Entry(lambda p, dt: p(dt) if p is not None else PolicyForceController.from_dir(
        default_policy_dir(AR10_ENV_ID), dt),
        params_from_file=lambda d: lambda dt: PolicyForceController.from_dir(d, dt), file_hint="DIR"),
}


def make_force_controller(spec: str, dt_s: float) -> ForceController:
    """Build a controller from "name" or "name:PATH" (see the module docstring)."""
    name, colon, path = spec.partition(":")
    entry = FORCE_CONTROLLERS.get(name)
    if entry is None:
        loadable = [f"{n}:{e.file_hint}" for n, e in FORCE_CONTROLLERS.items() if e.loads_files]
        raise ValueError(
            f"unknown force controller {spec!r}; valid: {sorted(FORCE_CONTROLLERS)} or {loadable}"
        )
    params = None
    if colon and not path.strip():
        raise LoadError(f"force controller spec {spec!r} has an empty path; give {name}:{entry.file_hint} "
                        f"or {name!r} alone for the defaults")
    if path:
        if not entry.loads_files:
            raise ValueError(f"force controller {name!r} takes no parameter file, got {spec!r}")
        file = Path(path)
        if not (file.is_dir() if entry.file_hint == "DIR" else file.is_file()):
            what = "folder" if entry.file_hint == "DIR" else "file"
            raise ValueError(f"parameter {what} {str(file)!r} of spec {spec!r} does not exist")
        if entry.params_from_file is not None:
            params = entry.params_from_file(file)
        else:
            params = load_params(file, entry.params_from_dict)
    return entry.build(params, dt_s)


def load_params(file: Path, from_dict: Callable[[dict[str, Any]], Any]) -> Any:
    """A parameter dataclass from a JSON file, every field checked by type first (`typed_fields`).

    `from_dict` is the dataclass's classmethod; its own checks (ordering, ranges) then run,
    and any error names the file.
    """
    where = Where(file)
    values = typed_fields(where, from_dict.__self__, read_json(file))
    try:
        return from_dict(values)
    except (TypeError, ValueError) as exc:
        raise LoadError(f"{file}: {exc}") from None
