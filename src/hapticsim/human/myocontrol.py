"""The myocontrol pipeline of Sec. II-B of the AR10 paper: sEMG in, sigma_input out.

Pre-processing (streaming, per channel): a 50 Hz notch, a 20 Hz Butterworth high-pass and
a 200 ms sliding RMS window. Calibration factors the RMS record of two open/close cycles
by non-negative matrix factorization, E_offline ~ S_M U_offline (Eq. 2); in operation the
neural drives are U(t) = S_M^+ E(t) (Eq. 3) and the closure level is
sigma_input = c_scale (u_e - u_f + c_offset) (Eq. 4), clipped to [-0.5, 0.5].

Sign convention (ours, fixed at calibration): sigma_input > 0 closes the hand. Flexion
raises u_f, so u_e - u_f falls; ``calibrate`` therefore picks c_scale < 0, which makes
flexion give positive sigma_input.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import signal

from hapticsim.human._dsp import RunningRms, StreamingSosFilter, check_block

N_CHANNELS = 2
N_DRIVES = 2  # n_U of Eq. 2
SIGMA_LIMIT = 0.5  # Eq. 4 maps into [-0.5, 0.5]


class CalibrationPhase(enum.IntEnum):
    """What the person was asked to do during a calibration sample."""

    REST = 0
    CLOSE = 1
    OPEN = 2


@dataclass(frozen=True)
class MyocontrolParams:
    """Pre-processing of Sec. II-B of the AR10 paper.

    Attributes:
        sample_rate_hz: sEMG rate (1 kHz, Sec. II-A).
        notch_hz: power-line notch frequency (50 Hz, Sec. II-B).
        notch_quality: Q of ``scipy.signal.iirnotch``; the paper gives none (ASSUMPTION:
            Q = 30, a -3 dB width of 50/30 = 1.7 Hz, which leaves the EMG band nearly
            untouched).
        highpass_hz: Butterworth high-pass cut-off (20 Hz, Sec. II-B).
        highpass_order: its order; the paper gives none (ASSUMPTION: 4, common in sEMG work).
        rms_window_s: sliding RMS window (200 ms, Sec. II-B).
    """

    sample_rate_hz: float = 1000.0
    notch_hz: float = 50.0
    notch_quality: float = 30.0
    highpass_hz: float = 20.0
    highpass_order: int = 4
    rms_window_s: float = 0.2

    def __post_init__(self) -> None:
        nyquist = self.sample_rate_hz / 2.0
        if self.sample_rate_hz <= 0:
            raise ValueError(f"sample_rate_hz must be > 0, got {self.sample_rate_hz}")
        if not 0 < self.notch_hz < nyquist:
            raise ValueError(f"notch_hz must be in (0, {nyquist}), got {self.notch_hz}")
        if not 0 < self.highpass_hz < nyquist:
            raise ValueError(f"highpass_hz must be in (0, {nyquist}), got {self.highpass_hz}")
        if self.notch_quality <= 0:
            raise ValueError(f"notch_quality must be > 0, got {self.notch_quality}")
        if self.highpass_order < 1:
            raise ValueError(f"highpass_order must be >= 1, got {self.highpass_order}")
        if self.rms_window_n < 1:
            raise ValueError(f"rms_window_s too short for the rate: {self.rms_window_s}")

    @property
    def rms_window_n(self) -> int:
        """RMS window length in samples (200 at 1 kHz)."""
        return int(round(self.rms_window_s * self.sample_rate_hz))

    def sos(self) -> np.ndarray:
        """Notch then high-pass as one second-order-section cascade."""
        b, a = signal.iirnotch(self.notch_hz, self.notch_quality, fs=self.sample_rate_hz)
        notch = signal.tf2sos(b, a)
        highpass = signal.butter(
            self.highpass_order, self.highpass_hz, btype="highpass",
            fs=self.sample_rate_hz, output="sos",
        )
        return np.vstack((notch, highpass))


class MyocontrolPipeline:
    """Streaming notch + high-pass + sliding RMS (Sec. II-B), two channels.

    Filter state starts at steady state for the first sample (so an electrode offset does
    not cause a start-up transient) and is carried across blocks; the RMS window starts
    filled with zeros. Nothing already processed is filtered again.
    """

    def __init__(self, params: MyocontrolParams | None = None) -> None:
        self.params = params if params is not None else MyocontrolParams()
        self.filter = StreamingSosFilter(self.params.sos(), N_CHANNELS, steady_state_start=True)
        self.rms = RunningRms(self.params.rms_window_n, N_CHANNELS)

    def reset(self) -> None:
        """Restart filters and empty the RMS window."""
        self.filter.reset()
        self.rms.reset()

    def process(self, raw_v: np.ndarray, *, last_only: bool = False) -> np.ndarray:
        """RMS after each sample, shape (n, 2) [V], for a raw block (n, 2) [V].

        With ``last_only`` only the RMS after the block's last sample, shape (2,), is
        returned (same state update, less work).
        """
        block = check_block(raw_v, N_CHANNELS, "raw_v")
        if block.shape[0] == 0:
            return self.rms.latest if last_only else block.copy()
        filtered = self.filter.run(block)
        return self.rms.run_last(filtered) if last_only else self.rms.run(filtered)

    def process_last_unchecked(self, raw_v: np.ndarray) -> np.ndarray:
        """``process(raw_v, last_only=True)`` for a block known to be finite (n >= 1, 2)."""
        return self.rms.run_last(self.filter.run(raw_v))

    @property
    def latest(self) -> np.ndarray:
        """RMS after the last processed sample, shape (2,) [V]."""
        return self.rms.latest


def nmf(
    x: np.ndarray,
    n_components: int,
    *,
    rng: np.random.Generator | None = None,
    w_init: np.ndarray | None = None,
    h_init: np.ndarray | None = None,
    max_iter: int = 1000,
    tol: float = 1e-7,
) -> tuple[np.ndarray, np.ndarray]:
    """Non-negative matrix factorization X ~ W H (Frobenius loss), by HALS.

    Hierarchical alternating least squares (Cichocki & Phan 2009; Gillis 2014): each row of
    H, then each column of W, is replaced by its exact non-negative least-squares update
    with the others fixed. It converges faster than Lee-Seung multiplicative updates and
    is what scikit-learn's ``solver="cd"`` also does.

    Args:
        x: (m, n) non-negative data.
        n_components: k, the inner dimension.
        rng: used for the random start when ``w_init``/``h_init`` are not given. The start
            is |N(0, 1)| * sqrt(mean(X)/k) (the scaling scikit-learn uses for
            ``init="random"``).
        w_init, h_init: explicit (m, k) and (k, n) non-negative start; both or neither.
        max_iter: maximum sweeps.
        tol: stop when ||X - WH||_F falls by less than tol ||X||_F over one sweep (or is
            itself below that).

    Returns:
        (W, H) with the columns of W scaled to unit Euclidean norm (H rescaled to match).
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"x must be 2-D, got shape {x.shape}")
    if not np.all(np.isfinite(x)) or x.min(initial=0.0) < 0:
        raise ValueError("x must be finite and non-negative")
    m, n = x.shape
    k = int(n_components)
    if k < 1:
        raise ValueError(f"n_components must be >= 1, got {n_components}")
    if (w_init is None) != (h_init is None):
        raise ValueError("give both w_init and h_init, or neither")
    if w_init is None:
        if rng is None:
            raise ValueError("nmf needs rng for a random start (or w_init and h_init)")
        scale = np.sqrt(x.mean() / k) if x.mean() > 0 else 1.0
        w = scale * np.abs(rng.standard_normal((m, k)))
        h = scale * np.abs(rng.standard_normal((k, n)))
    else:
        w = np.array(w_init, dtype=np.float64, copy=True)
        h = np.array(h_init, dtype=np.float64, copy=True)
        if w.shape != (m, k) or h.shape != (k, n):
            raise ValueError(f"w_init/h_init must be {(m, k)}/{(k, n)}, got {w.shape}/{h.shape}")
        if w.min() < 0 or h.min() < 0:
            raise ValueError("w_init and h_init must be non-negative")
    tiny = 1e-16 * max(float(x.max(initial=0.0)), 1.0)
    x_norm2 = float(np.sum(x * x))
    x_norm = np.sqrt(x_norm2)
    previous = np.inf
    # The long (n,) rows are updated in preallocated buffers: the same operations, in the
    # same order, as h[j] = max(tiny, h[j] + (wtx[j] - wtw[j] @ h) / wtw[j, j]), without
    # allocating a fresh row for every intermediate (n is 18000 for a calibration).
    row = np.empty(n)
    for _ in range(max_iter):
        wtx = w.T @ x
        wtw = w.T @ w
        for j in range(k):
            if wtw[j, j] > 0:
                np.matmul(wtw[j], h, out=row)
                np.subtract(wtx[j], row, out=row)
                row /= wtw[j, j]
                np.add(h[j], row, out=row)
                np.maximum(tiny, row, out=h[j])
        xht = x @ h.T
        hht = h @ h.T
        for j in range(k):
            if hht[j, j] > 0:
                w[:, j] = np.maximum(tiny, w[:, j] + (xht[:, j] - w @ hht[:, j]) / hht[j, j])
        # ||X - WH||^2 = ||X||^2 - 2 tr(W^T X H^T) + tr(W^T W H H^T), cheap from the products.
        err2 = x_norm2 - 2.0 * np.sum(w * xht) + np.sum((w.T @ w) * hht)
        err = np.sqrt(max(err2, 0.0))
        if previous - err <= tol * x_norm or err <= tol * x_norm:
            break
        previous = err
    norms = np.linalg.norm(w, axis=0)
    norms[norms == 0] = 1.0
    return w / norms, h * norms[:, None]


def _readonly(a: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.array(a, dtype=np.float64, copy=True)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class MyocontrolCalibration:
    """Result of the calibration phase (Phase 1, Sec. V-A of the AR10 paper).

    Attributes:
        synergy_matrix: S_M of Eq. 2, shape (2 channels, 2 drives); column 0 is the
            extensor drive u_e, column 1 the flexor drive u_f (the order of U in Eq. 3).
            Columns have unit norm.
        synergy_pinv: S_M^+ of Eq. 3, precomputed.
        c_scale, c_offset: constants of Eq. 4. c_scale < 0 so that flexion gives
            sigma_input > 0 (hand closes).
        drive_range: (min, max) of u_e - u_f over the calibration record, the range that
            Eq. 4 maps onto [-0.5, 0.5] (min to +0.5, max to -0.5).
    """

    synergy_matrix: np.ndarray
    synergy_pinv: np.ndarray
    c_scale: float
    c_offset: float
    drive_range: tuple[float, float] = field(default=(0.0, 0.0))

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "synergy_matrix",
            _readonly(self.synergy_matrix, (N_CHANNELS, N_DRIVES), "synergy_matrix"),
        )
        object.__setattr__(
            self, "synergy_pinv",
            _readonly(self.synergy_pinv, (N_DRIVES, N_CHANNELS), "synergy_pinv"),
        )
        object.__setattr__(self, "c_scale", float(self.c_scale))
        object.__setattr__(self, "c_offset", float(self.c_offset))
        object.__setattr__(self, "drive_range", tuple(float(v) for v in self.drive_range))
        p = self.synergy_pinv
        # u_e - u_f = d_flexor * e_1 + d_extensor * e_2, cached as floats for `sigma_input_scalar`.
        object.__setattr__(self, "_d_coef", (float(p[0, 0] - p[1, 0]), float(p[0, 1] - p[1, 1])))
        if not (np.isfinite(self.c_scale) and np.isfinite(self.c_offset)) or self.c_scale == 0:
            raise ValueError(f"c_scale must be finite and non-zero, c_offset finite; got "
                             f"{self.c_scale}, {self.c_offset}")

    def neural_drives(self, rms_v: np.ndarray) -> np.ndarray:
        """U = S_M^+ E (Eq. 3) for RMS of shape (2,) or (n, 2); columns [u_e, u_f]."""
        e = np.asarray(rms_v, dtype=np.float64)
        return e @ self.synergy_pinv.T

    def sigma_unclipped(self, rms_v: np.ndarray) -> np.ndarray | float:
        """c_scale (u_e - u_f + c_offset) of Eq. 4, before clipping."""
        u = self.neural_drives(rms_v)
        return self.c_scale * (u[..., 0] - u[..., 1] + self.c_offset)

    def sigma_input(self, rms_v: np.ndarray) -> np.ndarray | float:
        """sigma_input of Eq. 4, clipped to [-0.5, 0.5]; > 0 closes the hand."""
        return np.clip(self.sigma_unclipped(rms_v), -SIGMA_LIMIT, SIGMA_LIMIT)

    def sigma_input_scalar(self, rms_flexor_v: float, rms_extensor_v: float) -> float:
        """`sigma_input` for one sample, in plain floats (the per-period fast path)."""
        c1, c2 = self._d_coef
        d = c1 * rms_flexor_v + c2 * rms_extensor_v
        sigma = self.c_scale * (d + self.c_offset)
        return min(max(sigma, -SIGMA_LIMIT), SIGMA_LIMIT)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON/TOML-ready values."""
        return {
            "synergy_matrix": self.synergy_matrix.tolist(),
            "synergy_pinv": self.synergy_pinv.tolist(),
            "c_scale": self.c_scale,
            "c_offset": self.c_offset,
            "drive_range": list(self.drive_range),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MyocontrolCalibration:
        """Inverse of `to_dict`; unknown keys are an error."""
        expected = {"synergy_matrix", "synergy_pinv", "c_scale", "c_offset", "drive_range"}
        unknown = set(data) - expected
        if unknown:
            raise ValueError(
                f"unknown calibration keys {sorted(unknown)}; expected {sorted(expected)}"
            )
        return cls(**{**data, "drive_range": tuple(data.get("drive_range", (0.0, 0.0)))})


def calibrate(
    rms_offline_v: np.ndarray,
    phase: np.ndarray,
    *,
    max_iter: int = 1000,
) -> MyocontrolCalibration:
    """Fit S_M, c_scale and c_offset from a calibration record (Eq. 2-4 of the AR10 paper).

    Args:
        rms_offline_v: (n, 2) pipeline RMS over the calibration (E_offline transposed).
        phase: (n,) `CalibrationPhase` of each sample (the instruction given at the time).

    NMF starts deterministically from the mean RMS of the close and the open phases (as W)
    and their non-negative least-squares drives (as H), then runs HALS (`nmf`). The
    component that is larger while closing than while opening is the flexor drive u_f;
    the other is u_e. With U = S_M^+ E over the whole record, d = u_e - u_f spans
    [d_min, d_max]; c_offset = -(d_min + d_max)/2 and c_scale = -1/(d_max - d_min) send
    d_min (strongest flexion) to +0.5 and d_max (strongest extension) to -0.5.
    """
    e = np.asarray(rms_offline_v, dtype=np.float64)
    ph = np.asarray(phase)
    if e.ndim != 2 or e.shape[1] != N_CHANNELS:
        raise ValueError(f"rms_offline_v must have shape (n, 2), got {e.shape}")
    if ph.shape != (e.shape[0],):
        raise ValueError(f"phase must have shape ({e.shape[0]},), got {ph.shape}")
    close = ph == CalibrationPhase.CLOSE
    open_ = ph == CalibrationPhase.OPEN
    if not close.any() or not open_.any():
        raise ValueError("calibration record needs both CLOSE and OPEN samples")
    x = np.maximum(e.T, 0.0)  # E_offline, (2, n); RMS is >= 0 already
    w0 = np.column_stack((x[:, close].mean(axis=1), x[:, open_].mean(axis=1)))
    if np.linalg.matrix_rank(w0) < N_DRIVES:
        raise ValueError("close and open phases give parallel mean RMS; cannot separate drives")
    h0 = np.maximum(np.linalg.lstsq(w0, x, rcond=None)[0], 1e-12 * x.max())
    w, h = nmf(x, N_DRIVES, w_init=w0, h_init=h0, max_iter=max_iter)
    score = h[:, close].mean(axis=1) - h[:, open_].mean(axis=1)
    flexor = int(np.argmax(score))
    extensor = 1 - flexor
    if not (score[flexor] > 0 > score[extensor]):
        raise ValueError(
            f"NMF components do not separate closing from opening (scores {score.tolist()})"
        )
    s_m = w[:, [extensor, flexor]]
    s_pinv = np.linalg.pinv(s_m)
    u = x.T @ s_pinv.T
    d = u[:, 0] - u[:, 1]
    d_min, d_max = float(d.min()), float(d.max())
    if d_max - d_min <= 0:
        raise ValueError("calibration record has no spread in u_e - u_f")
    return MyocontrolCalibration(
        synergy_matrix=s_m,
        synergy_pinv=s_pinv,
        c_scale=-1.0 / (d_max - d_min),
        c_offset=-(d_min + d_max) / 2.0,
        drive_range=(d_min, d_max),
    )
