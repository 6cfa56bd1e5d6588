"""The data set T = [X, Y] of Sec. IV of the AR10 paper, as a plain container and file.

X = [F_ref, f_T, f_I, f_M] [N] and Y = [K_T, K_I, K_M], the gains (Eq. 15) a teacher
controller returned at the same control step. This module only holds, checks, saves and
loads the arrays; recording them in the simulated AR10 testbed is
`hapticsim.systems.ar10.nn_data`, training on them `hapticsim.controllers.nn.train_nn`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["NN_INPUTS", "NN_OUTPUTS", "DATA_FORMAT", "DATA_FORMAT_VERSION", "NnDataset", "save_npz_atomic"]

#: Input columns of X (Sec. IV): the force reference and the three sensor force magnitudes [N].
NN_INPUTS: tuple[str, ...] = ("F_ref", "f_T", "f_I", "f_M")
#: Output columns of Y (Sec. IV): the gains of Eq. 15 per finger [rad/s per unit sigma].
NN_OUTPUTS: tuple[str, ...] = ("K_T", "K_I", "K_M")
#: `format` field of the provenance of a data set file.
DATA_FORMAT = "hapticsim.nn_dataset"
DATA_FORMAT_VERSION = 1


def save_npz_atomic(path: str | Path, arrays: Mapping[str, np.ndarray], compress: bool = False) -> Path:
    """Write `arrays` to `path` as ``.npz`` through a temporary file and `os.replace`.

    An interrupted write (Ctrl-C, a crash) leaves no half-written file at `path`; an
    existing file there is replaced only once the new one is complete. The name is used
    as given (numpy would otherwise append ``.npz``).
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"cannot write {str(path)!r}: folder {str(path.parent)!r} does not exist")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            (np.savez_compressed if compress else np.savez)(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _readonly(array: np.ndarray, dtype) -> np.ndarray:
    out = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class NnDataset:
    """T = [X, Y] of Sec. IV with per-sample bookkeeping and provenance.

    Attributes:
        x: (n_s, 4) inputs [F_ref, f_T, f_I, f_M] [N].
        y: (n_s, 3) teacher gains [K_T, K_I, K_M] [rad/s per unit sigma].
        trial: (n_s,) index into ``provenance["trials"]`` of each sample's run.
        in_round: (n_s,) True for samples of the round (False: grasp phase and settling).
        provenance: JSON-compatible dict (teacher spec and parameters, grid, seeds,
            hapticsim version, date, per-trial summary).
    """

    x: np.ndarray
    y: np.ndarray
    trial: np.ndarray
    in_round: np.ndarray
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        x, y = np.asarray(self.x, dtype=np.float64), np.asarray(self.y, dtype=np.float64)
        n = x.shape[0] if x.ndim == 2 else -1
        errors = []
        if x.ndim != 2 or x.shape[1] != len(NN_INPUTS):
            errors.append(f"x must have shape (n, {len(NN_INPUTS)}) with columns {NN_INPUTS}, got {x.shape}")
        if y.shape != (n, len(NN_OUTPUTS)):
            errors.append(f"y must have shape ({n}, {len(NN_OUTPUTS)}) with columns {NN_OUTPUTS}, got {y.shape}")
        if np.shape(self.trial) != (n,) or np.shape(self.in_round) != (n,):
            errors.append(f"trial and in_round must have shape ({n},), got {np.shape(self.trial)} "
                          f"and {np.shape(self.in_round)}")
        if not errors and not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            errors.append("x and y must be finite")
        if errors:
            raise ValueError("invalid NnDataset: " + "; ".join(errors))
        object.__setattr__(self, "x", _readonly(x, np.float64))
        object.__setattr__(self, "y", _readonly(y, np.float64))
        object.__setattr__(self, "trial", _readonly(self.trial, np.int64))
        object.__setattr__(self, "in_round", _readonly(self.in_round, bool))
        object.__setattr__(self, "provenance", json.loads(json.dumps(dict(self.provenance))))

    @property
    def n_samples(self) -> int:
        """n_s of Sec. IV."""
        return int(self.x.shape[0])

    def save(self, path: str | Path) -> Path:
        """Write ``.npz`` (compressed) atomically: x, y, trial, in_round, provenance (JSON)."""
        return save_npz_atomic(path, {"x": self.x, "y": self.y, "trial": self.trial, "in_round": self.in_round,
                                      "provenance": np.array(json.dumps(self.provenance, sort_keys=True))},
                               compress=True)

    @classmethod
    def load(cls, path: str | Path) -> NnDataset:
        """Read a data set file; ValueError names the file and what is wrong with it."""
        path = Path(path)
        where = f"NN data set file {str(path)!r}"
        if not path.is_file():
            raise ValueError(f"{where} does not exist")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
        except Exception as exc:
            raise ValueError(f"{where} is not a readable .npz file: {exc}") from None
        missing = [k for k in ("x", "y", "trial", "in_round", "provenance") if k not in arrays]
        if missing:
            raise ValueError(f"{where} lacks arrays {missing}; a data set holds x, y, trial, in_round, provenance")
        try:
            provenance = json.loads(str(arrays["provenance"][()]))
        except (json.JSONDecodeError, TypeError, ValueError, IndexError) as exc:
            raise ValueError(f"{where}: provenance is not a JSON string: {exc}") from None
        if not isinstance(provenance, dict) or provenance.get("format") != DATA_FORMAT:
            raise ValueError(f"{where}: provenance format is not {DATA_FORMAT!r}")
        try:
            return cls(arrays["x"], arrays["y"], arrays["trial"], arrays["in_round"], provenance)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
