"""Neural-network force controller of Sec. IV of the AR10 paper.

A dense network maps X = [F_ref, f_T, f_I, f_M] [N] to the gains Y = [K_T, K_I, K_M]
the fuzzy controller of Sec. III-A produced on the same inputs (Eq. 15), trained on
data recorded from the simulated testbed (`hapticsim.systems.ar10.nn_data`; the data set
container is `hapticsim.controllers.nn_dataset.NnDataset`).

Network (Table I): 4 -> 64 -> 64 -> 3, ReLU after each hidden layer, a dense linear
output; z_1 = W_1 x + b_1 (Eq. 27), z_2 = W_2 a_1 + b_2 (Eq. 28), y = W_out a_2 + b_out
(Eq. 29), a_l = ReLU(z_l). Training (`train_nn`): the loss of Eq. 30, Adam (Eq. 31)
with eta = 1e-3, beta = (0.9, 0.999), eps = 1e-8, no regularisation, batch 32, 200
epochs, an 80/20 train/test split drawn with a fixed seed; inputs and outputs are
standardised with means and standard deviations fitted on the training split.

The model file is one ``.npz`` of plain arrays (no pickle): the six weight arrays, the
four scaler arrays, the gain range seen in training, and a JSON metadata string
(architecture, training configuration, data provenance, train/test MSE, and the training
envelope: the F_ref interval of the data, outside which `NnForceController` hands control
to the teacher that produced the data and warns once). Inference
(`NnForceController`) is pure numpy, so running a trained controller needs no torch;
torch is imported only by `train_nn`, `to_torch` and `build_torch_network` (function-local
imports: torch costs about 1 s to import and inference never needs it).

The teacher's FIS also uses each finger's force rate df/dt, which X does not contain
(the paper's choice of inputs): the network sees the force only at the current step and
learns, in effect, the gain averaged over the rates that occurred at each (F_ref, f).
"""

from __future__ import annotations

import json
import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from importlib.resources import as_file, files
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tqdm import tqdm

from hapticsim._version import __version__
from hapticsim.controllers.base import ForceController, tripod_inputs
from hapticsim.controllers.fuzzy import FuzzyController, FuzzyParams
from hapticsim.controllers.heuristic import HeuristicController, HeuristicParams
from hapticsim.controllers.nn_dataset import NN_INPUTS, NN_OUTPUTS, NnDataset, save_npz_atomic
from hapticsim.validation import MAX_MAGNITUDE, LoadError

if TYPE_CHECKING:  # pragma: no cover
    import torch

__all__ = [
    "NN_INPUTS",
    "NN_OUTPUTS",
    "LAYER_SIZES",
    "MODEL_FORMAT",
    "NnTrainConfig",
    "NnModel",
    "NnTrainResult",
    "NnForceController",
    "NnEnvelopeWarning",
    "model_envelope",
    "training_envelope",
    "build_torch_network",
    "default_model_path",
    "train_nn",
    "save_npz_atomic",
]

#: Layer widths of Table I: 4 inputs, two hidden layers of 64, 3 outputs.
LAYER_SIZES: tuple[int, ...] = (4, 64, 64, 3)
#: `format` field of the metadata of a model file.
MODEL_FORMAT = "hapticsim.nn_force_controller"
MODEL_FORMAT_VERSION = 1

# Weight arrays of the file, named after Eq. 27-29, with their shapes.
_WEIGHT_SHAPES: dict[str, tuple[int, ...]] = {
    "W1": (LAYER_SIZES[1], LAYER_SIZES[0]),
    "b1": (LAYER_SIZES[1],),
    "W2": (LAYER_SIZES[2], LAYER_SIZES[1]),
    "b2": (LAYER_SIZES[2],),
    "W_out": (LAYER_SIZES[3], LAYER_SIZES[2]),
    "b_out": (LAYER_SIZES[3],),
}
_SCALER_SHAPES: dict[str, tuple[int, ...]] = {
    "x_mean": (LAYER_SIZES[0],),
    "x_scale": (LAYER_SIZES[0],),
    "y_mean": (LAYER_SIZES[-1],),
    "y_scale": (LAYER_SIZES[-1],),
}
_RANGE_SHAPES: dict[str, tuple[int, ...]] = {
    "gain_min": (LAYER_SIZES[-1],),
    "gain_max": (LAYER_SIZES[-1],),
}
_ARRAY_SHAPES = {**_WEIGHT_SHAPES, **_SCALER_SHAPES, **_RANGE_SHAPES}
_ARCHITECTURE = {
    "layers": list(LAYER_SIZES),
    "activation": "relu",
    "output": "linear",
    "inputs": list(NN_INPUTS),
    "outputs": list(NN_OUTPUTS),
}
#: A standard deviation below this marks a constant column; its scale is set to 1.
_MIN_SCALE = 1e-12


def default_model_path() -> Path:
    """Path of the packaged default model, ``hapticsim/data/nn_default.npz``.

    Regenerate it from a source checkout with
    ``hapticsim train nn --out src/hapticsim/data/nn_default.npz``.
    """
    with as_file(files("hapticsim").joinpath("data", "nn_default.npz")) as path:
        return Path(path)


@dataclass(frozen=True)
class NnTrainConfig:
    """Training settings; the defaults are Table I and Eq. 31 of the AR10 paper.

    Attributes:
        epochs: passes over the training split (Table I: 200).
        batch_size: B of Eq. 30 (Table I: 32); the last batch of an epoch may be smaller.
        learning_rate: eta of Eq. 31 (Table I: 1e-3).
        betas: beta_1, beta_2 of Eq. 31 (0.9, 0.999).
        eps: epsilon of Eq. 31 (Table I: 1e-8).
        test_fraction: share of samples held out for testing (Sec. IV: 20 %).
        seed: seeds the split, the weight initialisation and the batch order.
    """

    epochs: int = 200
    batch_size: int = 32
    learning_rate: float = 1e-3
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-8
    test_fraction: float = 0.2
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "betas", tuple(float(b) for b in self.betas))
        errors = []
        if not (isinstance(self.epochs, int) and self.epochs >= 1):
            errors.append(f"epochs must be an integer >= 1, got {self.epochs!r}")
        if not (isinstance(self.batch_size, int) and self.batch_size >= 1):
            errors.append(f"batch_size must be an integer >= 1, got {self.batch_size!r}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            errors.append(f"learning_rate must be > 0, got {self.learning_rate!r}")
        if len(self.betas) != 2 or not all(0.0 <= b < 1.0 for b in self.betas):
            errors.append(f"betas must be two numbers in [0, 1), got {self.betas!r}")
        if not (math.isfinite(self.eps) and self.eps > 0):
            errors.append(f"eps must be > 0, got {self.eps!r}")
        if not (0.0 < self.test_fraction < 1.0):
            errors.append(f"test_fraction must be in (0, 1), got {self.test_fraction!r}")
        if not isinstance(self.seed, int):
            errors.append(f"seed must be an integer, got {self.seed!r}")
        if errors:
            raise ValueError("invalid NnTrainConfig: " + "; ".join(errors))


def _as_float_array(name: str, value: Any) -> np.ndarray:
    array = np.array(value, dtype=np.float64)  # a copy, so the model owns its arrays
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class NnModel:
    """A trained network of Table I with its scalers and the gain range seen in training.

    Attributes:
        W1, b1, W2, b2, W_out, b_out: weights and biases of Eq. 27-29, shapes
            (64, 4), (64,), (64, 64), (64,), (3, 64), (3,).
        x_mean, x_scale: standardisation of X (fitted on the training split), (4,).
        y_mean, y_scale: standardisation of Y, (3,); the network predicts
            (Y - y_mean) / y_scale.
        gain_min, gain_max: per-finger gain range the controller clips to, (3,),
            gain_min >= 0.
        metadata: JSON-compatible dict (architecture, training, data, mse).
    """

    W1: np.ndarray
    b1: np.ndarray
    W2: np.ndarray
    b2: np.ndarray
    W_out: np.ndarray
    b_out: np.ndarray
    x_mean: np.ndarray
    x_scale: np.ndarray
    y_mean: np.ndarray
    y_scale: np.ndarray
    gain_min: np.ndarray
    gain_max: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        errors = _model_errors({name: getattr(self, name) for name in _ARRAY_SHAPES})
        if errors:
            raise ValueError("invalid NnModel: " + "; ".join(errors))
        for name in _ARRAY_SHAPES:
            object.__setattr__(self, name, _as_float_array(name, getattr(self, name)))
        object.__setattr__(self, "metadata", json.loads(json.dumps(dict(self.metadata))))

    # ----- inference (reference implementation, batched) -------------------------------
    def forward_standardized(self, x_std: np.ndarray) -> np.ndarray:
        """Eq. 27-29 on standardised inputs, shape (n, 4) -> (n, 3) standardised outputs."""
        a1 = np.maximum(x_std @ self.W1.T + self.b1, 0.0)  # Eq. 27, a_1 = ReLU(z_1)
        a2 = np.maximum(a1 @ self.W2.T + self.b2, 0.0)  # Eq. 28
        return a2 @ self.W_out.T + self.b_out  # Eq. 29

    def predict(self, x: np.ndarray, clip: bool = True) -> np.ndarray:
        """Gains for X = [F_ref, f_T, f_I, f_M] [N], shape (n, 4) or (4,) -> (n, 3) or (3,).

        With `clip` the gains are limited to [gain_min, gain_max] as in the controller.
        """
        x = np.asarray(x, dtype=np.float64)
        if x.shape[-1:] != (LAYER_SIZES[0],) or x.ndim > 2:
            raise ValueError(f"X must have shape (n, 4) or (4,) with columns {NN_INPUTS}, got {x.shape}")
        y = self.forward_standardized((x - self.x_mean) / self.x_scale) * self.y_scale + self.y_mean
        return np.clip(y, self.gain_min, self.gain_max) if clip else y

    # ----- file --------------------------------------------------------------------------
    def arrays(self) -> dict[str, np.ndarray]:
        """The file's arrays: weights, scalers, gain range and the metadata JSON string."""
        out = {name: np.asarray(getattr(self, name)) for name in _ARRAY_SHAPES}
        out["metadata"] = np.array(json.dumps(self.metadata, sort_keys=True))
        return out

    def save(self, path: str | Path) -> Path:
        """Write the model to `path` (``.npz``) atomically; returns the path."""
        return save_npz_atomic(path, self.arrays())

    @classmethod
    def load(cls, path: str | Path) -> NnModel:
        """Read a model file; LoadError (a ValueError) names the file and what is wrong with it."""
        path = Path(path)
        where = f"NN model file {str(path)!r}"
        if not path.is_file():
            raise LoadError(f"{where} does not exist")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
        except Exception as exc:  # zipfile/pickle/format errors all mean "not a model file"
            raise LoadError(f"{where} is not a readable .npz file: {exc}") from None
        missing = [name for name in (*_ARRAY_SHAPES, "metadata") if name not in arrays]
        if missing:
            kinds = []
            if any(n in _WEIGHT_SHAPES for n in missing):
                kinds.append("weights")
            if any(n in _SCALER_SHAPES for n in missing):
                kinds.append("scalers")
            if any(n in _RANGE_SHAPES for n in missing):
                kinds.append("gain range")
            if "metadata" in missing:
                kinds.append("metadata")
            raise LoadError(
                f"{where} lacks {' and '.join(kinds)}: missing arrays {missing}; "
                f"a model file holds {sorted((*_ARRAY_SHAPES, 'metadata'))}"
            )
        try:
            metadata = json.loads(str(arrays["metadata"][()]))
        except (json.JSONDecodeError, TypeError, ValueError, IndexError, RecursionError) as exc:
            raise LoadError(f"{where}: metadata is not a JSON string: {exc}") from None
        if not isinstance(metadata, dict):
            raise LoadError(f"{where}: metadata must be a JSON object, got {type(metadata).__name__}")
        errors = _metadata_errors(metadata) + _model_errors({n: arrays[n] for n in _ARRAY_SHAPES})
        if errors:
            raise LoadError(f"{where} is not a valid model of Table I: " + "; ".join(errors))
        return cls(**{n: arrays[n] for n in _ARRAY_SHAPES}, metadata=metadata)

    # ----- torch -------------------------------------------------------------------------
    def to_torch(self, dtype: torch.dtype | None = None) -> torch.nn.Sequential:
        """The same network as a torch module (standardised in, standardised out)."""
        import torch  # start-up cost: about 1 s, and inference never needs it

        net = build_torch_network(dtype or torch.float64)
        with torch.no_grad():
            for layer, (w, b) in zip(net[::2], (("W1", "b1"), ("W2", "b2"), ("W_out", "b_out"))):
                layer.weight.copy_(torch.tensor(np.array(getattr(self, w))))
                layer.bias.copy_(torch.tensor(np.array(getattr(self, b))))
        return net


def _model_errors(arrays: Mapping[str, Any]) -> list[str]:
    errors = []
    for name, shape in _ARRAY_SHAPES.items():
        try:
            array = np.asarray(arrays[name], dtype=np.float64)
        except (TypeError, ValueError):
            errors.append(f"{name} is not numeric")
            continue
        if array.shape != shape:
            errors.append(f"{name} has shape {array.shape}, expected {shape} "
                          f"(Table I: {' -> '.join(map(str, LAYER_SIZES))})")
        elif not np.all(np.isfinite(array)):
            errors.append(f"{name} has non-finite entries")
        elif np.any(np.abs(array) > MAX_MAGNITUDE):  # finite but absurd: overflows in the first trial
            errors.append(f"{name} has entries beyond +-{MAX_MAGNITUDE:g}")
    if errors:
        return errors
    if np.any(np.asarray(arrays["x_scale"]) <= 0) or np.any(np.asarray(arrays["y_scale"]) <= 0):
        errors.append("scalers x_scale and y_scale must be > 0")
    gain_min, gain_max = np.asarray(arrays["gain_min"]), np.asarray(arrays["gain_max"])
    if np.any(gain_min < 0) or np.any(gain_max < gain_min):
        errors.append(f"gain range must satisfy 0 <= gain_min <= gain_max, got "
                      f"{gain_min.tolist()} and {gain_max.tolist()}")
    return errors


def _metadata_errors(metadata: Mapping[str, Any]) -> list[str]:
    errors = []
    if metadata.get("format") != MODEL_FORMAT:
        errors.append(f"metadata format is {metadata.get('format')!r}, expected {MODEL_FORMAT!r}")
    architecture = metadata.get("architecture")
    if not isinstance(architecture, dict):
        errors.append("metadata has no architecture")
    else:
        for key, expected in _ARCHITECTURE.items():
            if architecture.get(key) != expected:
                errors.append(f"architecture {key} is {architecture.get(key)!r}, expected {expected!r}")
    return errors


class NnForceController:
    """`ForceController` whose gains come from the network of Sec. IV (pure numpy).

    Input per call: X = [F_ref, f_T, f_I, f_M], with F_ref the thumb's reference
    ``reference_n[0]`` (in every finger-reference mode of the AR10 task the thumb's
    reference is F_ref) and f the three sensor force magnitudes [N]. The controller is
    stateless: it sees no force rate (see the module docstring). `reset()` only forgets
    the last finite forces.

    The input and output standardisation is folded into the first and last layers once
    (W1 / x_scale, b_out * y_scale + y_mean), and every call reuses preallocated arrays,
    so one call costs a few microseconds. Gains are clipped to [gain_min, gain_max], the
    per-finger range of the fuzzy gains in the training data (gain_min >= 0): the
    teacher's gains are convex combinations of its output peaks (Eq. 15), so the
    network is not allowed to extrapolate beyond what it was shown, nor to go negative.

    A non-finite force reading freezes its finger (gain 0, the "otherwise" branch of
    Eq. 10, as in `FuzzyController`); the network is fed that finger's last finite
    reading (0 before any). A non-finite reference is a ValueError.

    Training envelope (`model_envelope`): the F_ref interval over which the training
    data holds whole approaches from free air (`training_envelope`), stored in the model
    file (metadata ``envelope``; files written before it get the interval of their
    data's staircases, ``data.target_sets_n``). A network knows
    nothing outside it (trained on 0.8-1.2 N it dropped the object at 0.5 N and 3 N),
    so whenever F_ref lies outside, this controller hands the call to its teacher, the
    controller that produced the training data (``data.controller`` with its saved
    ``data.controller_params``: fuzzy or heuristic; no ``data.controller``: the default
    fuzzy controller), and warns once per controller
    (`NnEnvelopeWarning`, one message per envelope and teacher, so Python shows it once
    per process). The teacher's state is reset each time control passes to it;
    `fallback_calls` counts its calls. The force inputs are not checked: the data
    covers free-air closing (0 N) up to each trial's transients (``force_n_min`` /
    ``force_n_max`` in the envelope, for information). A model without any envelope
    (hand-made) is used everywhere, with one warning at construction.

    Args:
        model: an `NnModel`, a path to a model file, or None for the packaged default.
        dt_s: control period [s] (kept for the protocol; the network is static).
    """

    name: str = "nn"

    def __init__(self, model: NnModel | str | Path | None = None, dt_s: float = 0.02) -> None:
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        if model is None:
            path = default_model_path()
            if not path.is_file():
                raise ValueError(
                    f"the packaged default NN model {str(path)!r} is missing; regenerate it with "
                    "'hapticsim train nn --out src/hapticsim/data/nn_default.npz'"
                )
            model = NnModel.load(path)
        elif not isinstance(model, NnModel):
            model = NnModel.load(model)
        self.model = model
        self.dt_s = float(dt_s)
        self.envelope_n = model_envelope(model)
        self.teacher: ForceController | None = None
        if self.envelope_n is None:
            warnings.warn("NN force controller: the model has no training envelope; F_ref is not checked "
                          "against it (models from `train nn` store one)", NnEnvelopeWarning, stacklevel=2)
        else:
            self.teacher = _teacher(model, self.dt_s)
        self._teacher_spec = str(model.metadata.get("data", {}).get("controller", "fuzzy"))
        self._ref_low, self._ref_high = -math.inf, math.inf
        if self.envelope_n is not None:
            slack = 1e-9 * max(1.0, abs(self.envelope_n[1]))  # rounding of the recorded F_ref
            self._ref_low, self._ref_high = self.envelope_n[0] - slack, self.envelope_n[1] + slack
        self._outside = False
        self._warned = False
        self.fallback_calls = 0
        # Standardisation folded into the outer layers (exact up to rounding):
        # W1 ((x - m) / s) + b1 = (W1 / s) x + (b1 - (W1 / s) m), and likewise at the output.
        # Each bias is appended to its matrix as a last column and each layer's input
        # carries a constant 1 as its last entry, so a layer is one matrix-vector product.
        w1 = model.W1 / model.x_scale
        w_out = model.W_out * model.y_scale[:, None]
        self._w1 = np.ascontiguousarray(np.hstack([w1, (model.b1 - w1 @ model.x_mean)[:, None]]))
        self._w2 = np.ascontiguousarray(np.hstack([model.W2, model.b2[:, None]]))
        self._w3 = np.ascontiguousarray(np.hstack([w_out, (model.b_out * model.y_scale + model.y_mean)[:, None]]))
        self._low, self._high = model.gain_min.copy(), model.gain_max.copy()
        self._x = np.ones(LAYER_SIZES[0] + 1)  # [F_ref, f_T, f_I, f_M, 1]
        self._a1 = np.ones(LAYER_SIZES[1] + 1)  # [a_1, 1]
        self._a2 = np.ones(LAYER_SIZES[2] + 1)  # [a_2, 1]
        self._y = np.zeros(LAYER_SIZES[3])
        # Views reused by every call: the forces part of x (which also keeps the last
        # finite readings) and the activations without their constant 1.
        self._f = self._x[1:4]
        self._z1 = self._a1[:-1]
        self._z2 = self._a2[:-1]
        self.reset()

    def reset(self) -> None:
        """Forget the last finite force readings (used only for non-finite inputs) and the teacher's state."""
        self._f[:] = 0.0
        self._outside = False
        if self.teacher is not None:
            self.teacher.reset()

    def outside_envelope(self, reference_n: float) -> bool:
        """Whether F_ref [N] lies outside the training envelope (False without one)."""
        return not (self._ref_low <= reference_n <= self._ref_high)

    def warn_outside(self, references_n) -> bool:
        """Warn once (`NnEnvelopeWarning`) if any of `references_n` [N] is outside; True if so."""
        if any(self.outside_envelope(float(r)) for r in references_n):
            if not self._warned:
                low, high = self.envelope_n
                warnings.warn(f"NN force controller: F_ref outside its training envelope [{low:g}, {high:g}] N; "
                              f"its teacher {self._teacher_spec!r} schedules the gains there",
                              NnEnvelopeWarning, stacklevel=1)  # one location: shown once per process
                self._warned = True
            return True
        return False

    def __call__(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        """Gains K_T, K_I, K_M [rad/s per unit sigma] from references and |f| [N], (3,)."""
        reference, force = tripod_inputs(reference_n, force_n)
        f_ref = float(reference[0]) if reference.ndim else float(reference)
        if not math.isfinite(f_ref):
            raise ValueError(f"reference_n must be finite, got {reference.tolist()}")
        if not (self._ref_low <= f_ref <= self._ref_high):  # outside the training envelope
            return self._teacher_call(reference_n, force_n)
        self._outside = False
        x, z1, z2, y = self._x, self._z1, self._z2, self._y
        x[0] = f_ref
        finite = math.isfinite(force[0]) and math.isfinite(force[1]) and math.isfinite(force[2])
        if finite:
            self._f[:] = force
        else:  # keep the last finite reading of the bad finger(s) as its input
            ok = np.isfinite(force)
            self._f[ok] = force[ok]
        np.dot(self._w1, x, out=z1)  # Eq. 27, input scaler and b_1 folded in
        np.maximum(z1, 0.0, out=z1)  # a_1 = ReLU(z_1)
        np.dot(self._w2, self._a1, out=z2)  # Eq. 28
        np.maximum(z2, 0.0, out=z2)
        np.dot(self._w3, self._a2, out=y)  # Eq. 29, output scaler folded in
        np.minimum(y, self._high, out=y)  # the gain range of the training data
        np.maximum(y, self._low, out=y)
        gains = y.copy()
        if not finite:
            gains[~ok] = 0.0
        return gains

    def _teacher_call(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        """Outside the envelope: the teacher's gains (its state reset on each hand-over)."""
        if not self._outside:
            self.teacher.reset()
            self._outside = True
        if not self._warned:
            self.warn_outside([float(np.asarray(reference_n, dtype=np.float64).flat[0])])
        self.fallback_calls += 1
        return np.asarray(self.teacher(reference_n, force_n), dtype=np.float64)


class NnEnvelopeWarning(UserWarning):
    """A learned controller was asked for inputs outside its training envelope."""


def model_envelope(model: NnModel) -> tuple[float, float] | None:
    """F_ref interval [N] the model was trained on: metadata ``envelope.reference_n``, else
    the span of ``data.target_sets_n`` (files written before envelopes), else None."""
    envelope = model.metadata.get("envelope")
    if isinstance(envelope, dict) and "reference_n" in envelope:
        low, high = (float(v) for v in envelope["reference_n"])
        return low, high
    sets = model.metadata.get("data", {}).get("target_sets_n") if isinstance(model.metadata.get("data"), dict) else None
    levels = [float(t) for targets in sets or () for t in targets]
    return (min(levels), max(levels)) if levels else None


#: Teachers a model can fall back to: the spec's name -> (parameter class, controller class).
_TEACHERS = {"fuzzy": (FuzzyParams, FuzzyController), "heuristic": (HeuristicParams, HeuristicController)}


def _teacher(model: NnModel, dt_s: float) -> ForceController:
    """The teacher named by the model's data provenance, with its saved parameters."""
    data = model.metadata.get("data") if isinstance(model.metadata.get("data"), dict) else {}
    spec = str(data.get("controller", "fuzzy"))
    name = spec.partition(":")[0]
    if name not in _TEACHERS:
        raise ValueError(f"NN model: teacher {spec!r} is not one this controller can fall back to outside its "
                         f"training envelope; known: {sorted(_TEACHERS)}")
    params_cls, controller_cls = _TEACHERS[name]
    saved = data.get("controller_params")
    if saved is None and spec != name:
        raise ValueError(f"NN model: teacher {spec!r} loaded parameters, but the model file does not hold them "
                         "(data.controller_params); the controller cannot fall back to it")
    params = params_cls.from_dict(saved) if saved is not None else None
    return controller_cls(params, dt_s)


# ----- training -------------------------------------------------------------------------
def build_torch_network(dtype: torch.dtype | None = None) -> torch.nn.Sequential:
    """The network of Table I in torch: Linear(4, 64), ReLU, Linear(64, 64), ReLU, Linear(64, 3)."""
    import torch  # start-up cost: about 1 s, and inference never needs it
    from torch import nn

    sizes = LAYER_SIZES
    net = nn.Sequential(nn.Linear(sizes[0], sizes[1]), nn.ReLU(), nn.Linear(sizes[1], sizes[2]),
                        nn.ReLU(), nn.Linear(sizes[2], sizes[3]))
    return net.to(dtype or torch.float64)


@dataclass(frozen=True)
class NnTrainResult:
    """A trained model and how training went.

    Attributes:
        model: the `NnModel` (its metadata holds the same numbers).
        history: per epoch, train and test MSE in standardised units (``train_mse_std``,
            ``test_mse_std``) and the wall time since training started (``wall_s``).
        train_wall_s: wall time of the epochs [s].
    """

    model: NnModel
    history: dict[str, list[float]]
    train_wall_s: float


def _scalers(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = values.mean(axis=0)
    scale = values.std(axis=0)
    return mean, np.where(scale < _MIN_SCALE, 1.0, scale)


def _mse(a: np.ndarray, b: np.ndarray) -> float:
    """Mean over samples and outputs of the squared error (Eq. 30 divided by 3)."""
    return float(np.mean((a - b) ** 2))


def train_nn(dataset: NnDataset, config: NnTrainConfig | None = None, progress: bool = True) -> NnTrainResult:
    """Train the network of Table I on a data set of Sec. IV (Eq. 27-31).

    Split 80/20 by a permutation from ``numpy.random.default_rng(config.seed)``; scalers
    fitted on the training split; weights initialised by torch's default (Kaiming
    uniform) under ``torch.manual_seed(config.seed)``; each epoch visits the training
    split in a random order (a seeded torch.Generator) in batches of 32, minimising
    Eq. 30, L = (1/B) sum_b ||Y_b - Y_hat_b||^2, with Adam (Eq. 31). Runs in float64 on
    one CPU thread with torch's deterministic algorithms, so the same data and seed give
    bit-identical weights; torch's global RNG, thread count and determinism flag are
    restored afterwards.

    Reported MSE is the mean over samples and the three gains (Eq. 30 / 3), on the
    standardised outputs and in original units [(rad/s per unit sigma)^2]. Consecutive
    control steps are strongly correlated, so a random split makes the test MSE an
    optimistic estimate of generalisation to new trials.
    """
    import torch  # start-up cost: about 1 s, and inference never needs it

    config = config or NnTrainConfig()
    x, y = np.asarray(dataset.x, dtype=np.float64), np.asarray(dataset.y, dtype=np.float64)
    n = x.shape[0]
    n_test = int(round(config.test_fraction * n))
    if n_test < 1 or n - n_test < 1:
        raise ValueError(f"data set has {n} samples; need enough for a {config.test_fraction:.0%} "
                         "test split with at least one sample on each side")
    order = np.random.default_rng(config.seed).permutation(n)
    test_idx, train_idx = np.sort(order[:n_test]), np.sort(order[n_test:])
    x_mean, x_scale = _scalers(x[train_idx])
    y_mean, y_scale = _scalers(y[train_idx])
    xs, ys = (x - x_mean) / x_scale, (y - y_mean) / y_scale

    threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    history: dict[str, list[float]] = {"train_mse_std": [], "test_mse_std": [], "wall_s": []}
    try:
        torch.set_num_threads(1)
        torch.use_deterministic_algorithms(True)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            net = build_torch_network(torch.float64)
            generator = torch.Generator().manual_seed(config.seed)
            optimizer, implementation = _adam(net, config)
            x_train, y_train = torch.from_numpy(xs[train_idx]), torch.from_numpy(ys[train_idx])
            x_test, y_test = torch.from_numpy(xs[test_idx]), torch.from_numpy(ys[test_idx])
            n_train, batch = x_train.shape[0], config.batch_size
            bar = _progress(config.epochs, progress)
            start = time.perf_counter()
            for _ in bar:
                net.train()
                perm = torch.randperm(n_train, generator=generator)
                for first in range(0, n_train, batch):
                    idx = perm[first:first + batch]
                    residual = y_train[idx] - net(x_train[idx])
                    loss = residual.square().sum(dim=1).mean()  # Eq. 30
                    optimizer.zero_grad(set_to_none=True)
                    loss.backward()
                    optimizer.step()  # Eq. 31
                with torch.no_grad():
                    train_mse = float(torch.mean((net(x_train) - y_train) ** 2))
                    test_mse = float(torch.mean((net(x_test) - y_test) ** 2))
                history["train_mse_std"].append(train_mse)
                history["test_mse_std"].append(test_mse)
                history["wall_s"].append(time.perf_counter() - start)
                if hasattr(bar, "set_postfix"):
                    bar.set_postfix(train_mse=f"{train_mse:.4f}", test_mse=f"{test_mse:.4f}")
            wall_s = time.perf_counter() - start
            if hasattr(bar, "close"):
                bar.close()
    finally:
        torch.set_num_threads(threads)
        torch.use_deterministic_algorithms(deterministic)

    layers = [net[0], net[2], net[4]]
    weights = {}
    for (w_name, b_name), layer in zip((("W1", "b1"), ("W2", "b2"), ("W_out", "b_out")), layers):
        weights[w_name] = layer.weight.detach().numpy().copy()
        weights[b_name] = layer.bias.detach().numpy().copy()
    gain_min = np.maximum(y[train_idx].min(axis=0), 0.0)
    gain_max = np.maximum(y[train_idx].max(axis=0), gain_min)
    draft = NnModel(**weights, x_mean=x_mean, x_scale=x_scale, y_mean=y_mean, y_scale=y_scale,
                    gain_min=gain_min, gain_max=gain_max)
    mse = {
        "train_mse_std": _mse(draft.forward_standardized(xs[train_idx]), ys[train_idx]),
        "test_mse_std": _mse(draft.forward_standardized(xs[test_idx]), ys[test_idx]),
        "train_mse": _mse(draft.predict(x[train_idx], clip=False), y[train_idx]),
        "test_mse": _mse(draft.predict(x[test_idx], clip=False), y[test_idx]),
        "test_mse_clipped": _mse(draft.predict(x[test_idx]), y[test_idx]),
        "test_mse_per_output": np.mean((draft.predict(x[test_idx], clip=False) - y[test_idx]) ** 2,
                                       axis=0).tolist(),
        "units": "std: standardised outputs; otherwise (rad/s per unit sigma)^2; mean over samples and gains",
    }
    metadata = {
        "format": MODEL_FORMAT,
        "format_version": MODEL_FORMAT_VERSION,
        "architecture": dict(_ARCHITECTURE),
        "training": {**asdict(config), "betas": list(config.betas), "loss": "Eq. 30",
                     "optimizer": f"Adam (Eq. 31), torch {implementation}", "regularization": None,
                     "dtype": "float64",
                     "n_train": int(n - n_test), "n_test": int(n_test), "torch_version": torch.__version__,
                     "wall_s": round(wall_s, 3)},
        "mse": mse,
        "envelope": training_envelope(x),
        "data": dataset.provenance,
        "hapticsim_version": __version__,
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    model = NnModel(**weights, x_mean=x_mean, x_scale=x_scale, y_mean=y_mean, y_scale=y_scale,
                    gain_min=gain_min, gain_max=gain_max, metadata=metadata)
    return NnTrainResult(model, history, wall_s)


#: A sample belongs to an approach from free air when its thumb force is below this share of F_ref.
APPROACH_FORCE_SHARE = 0.1


def training_envelope(x: np.ndarray) -> dict[str, Any]:
    """The references a data set covers from free air up, and what else it saw [N].

    ``reference_n`` is the F_ref interval of the samples whose thumb force is below
    `APPROACH_FORCE_SHARE` x F_ref: the references at which the data holds a whole
    approach (free-air closing, contact, rise to the level). A reference reached only by
    a step from a nearby level is not in it: the packaged data steps 8 -> 12 -> 10 N, so
    it saw F_ref = 12 N only with about 8 N already in the hand, and trained on that alone
    the network left a fresh 10-12 N grasp near 3 N (reference sweep,
    benchmarks/nn_reference_sweep.py). ``reference_n_seen`` is the full F_ref range,
    ``force_n_min`` / ``force_n_max`` each finger's force range, for information. Stored
    in the model file's metadata as ``envelope``; `NnForceController` hands control to
    the teacher whenever F_ref leaves ``reference_n`` (see its docstring). Without any
    approach sample (a hand-made data set) ``reference_n`` is the full range.
    """
    x = np.asarray(x, dtype=np.float64)
    approach = x[:, 1] < APPROACH_FORCE_SHARE * x[:, 0]
    refs = x[approach, 0] if np.any(approach) else x[:, 0]
    return {"reference_n": [float(refs.min()), float(refs.max())],
            "reference_n_seen": [float(x[:, 0].min()), float(x[:, 0].max())],
            "approach_force_share": APPROACH_FORCE_SHARE,
            "force_n_min": x[:, 1:].min(axis=0).tolist(), "force_n_max": x[:, 1:].max(axis=0).tolist(),
            "outside": "teacher"}


def _adam(net: torch.nn.Module, config: NnTrainConfig) -> tuple[torch.optim.Adam, str]:
    """Adam of Eq. 31, torch's fused kernel where this torch has one for CPU (faster, same rule)."""
    import torch  # start-up cost: about 1 s, and inference never needs it

    kwargs = {"lr": config.learning_rate, "betas": config.betas, "eps": config.eps, "weight_decay": 0.0}
    try:
        return torch.optim.Adam(net.parameters(), fused=True, **kwargs), "fused"
    except (RuntimeError, TypeError, ValueError):
        return torch.optim.Adam(net.parameters(), foreach=False, **kwargs), "for-loop"


def _progress(epochs: int, enabled: bool):
    if not enabled:
        return range(epochs)
    return tqdm(range(epochs), desc="train nn", unit="epoch", leave=True)
