"""Streaming signal-processing blocks shared by the sEMG generator and the myocontrol pipeline.

Every block keeps its own state between calls, so feeding a signal in pieces gives the
same output as feeding it whole (up to floating-point rounding), and no call looks back
at samples it has already processed.
"""

from __future__ import annotations

import numpy as np
from scipy import signal


def check_block(x: np.ndarray, n_channels: int, name: str) -> np.ndarray:
    """``x`` as a finite float64 array of shape (n, n_channels), or ValueError."""
    block = np.asarray(x, dtype=np.float64)
    if block.ndim != 2 or block.shape[1] != n_channels:
        raise ValueError(f"{name} must have shape (n, {n_channels}), got {block.shape}")
    if not np.isfinite(block.sum()) and not np.all(np.isfinite(block)):
        raise ValueError(f"{name} contains NaN or inf")
    return block


class StreamingSosFilter:
    """A second-order-section IIR filter applied per channel, with state kept between calls.

    The state is that of ``scipy.signal.sosfilt`` (transposed direct form II per section,
    shape (n_sections, 2, n_channels)). Blocks of up to ``max_block_n`` samples are
    filtered as one matrix product with the filter's block state-space form (precomputed
    per block length), which avoids the per-call overhead of ``sosfilt`` for the 20-sample
    blocks of a 50 Hz loop; longer blocks go through ``sosfilt`` itself. Both paths carry
    the same state, and agree to rounding.

    Args:
        sos: (n_sections, 6) filter as returned by ``scipy.signal`` with ``output="sos"``.
        n_channels: number of columns of every block.
        steady_state_start: if True, the state is set on the first sample so that a
            constant input equal to that sample passes without a start-up transient
            (``scipy.signal.sosfilt_zi`` times the first sample). If False, the filter
            starts at rest (zero state).
        max_block_n: longest block filtered by the matrix form.
    """

    def __init__(self, sos: np.ndarray, n_channels: int, *, steady_state_start: bool,
                 max_block_n: int = 128) -> None:
        self.sos = np.array(sos, dtype=np.float64, copy=True)
        if self.sos.ndim != 2 or self.sos.shape[1] != 6:
            raise ValueError(f"sos must have shape (n_sections, 6), got {self.sos.shape}")
        if not np.allclose(self.sos[:, 3], 1.0):
            raise ValueError("sos must have a0 = 1 in every section")
        self.n_channels = int(n_channels)
        self.steady_state_start = bool(steady_state_start)
        self.max_block_n = int(max_block_n)
        self._n_sections = self.sos.shape[0]
        self._zi_unit = signal.sosfilt_zi(self.sos)  # (n_sections, 2)
        self._a, self._b, self._c, self._d = self._state_space()
        self._blocks: dict[int, np.ndarray] = {}
        self._stack_buffers: dict[int, np.ndarray] = {}
        self._state: np.ndarray | None = None  # (2 n_sections, n_channels)
        self.reset()

    def _one_sample(self, state: np.ndarray, x: float) -> tuple[np.ndarray, float]:
        """One sample of the sosfilt recursion (used once, to read off A, B, C, D)."""
        state = state.copy()
        u = x
        for i, (b0, b1, b2, _, a1, a2) in enumerate(self.sos):
            y = b0 * u + state[2 * i]
            state[2 * i] = b1 * u - a1 * y + state[2 * i + 1]
            state[2 * i + 1] = b2 * u - a2 * y
            u = y
        return state, u

    def _state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        n_state = 2 * self._n_sections
        a = np.empty((n_state, n_state))
        c = np.empty(n_state)
        for j in range(n_state):
            e = np.zeros(n_state)
            e[j] = 1.0
            a[:, j], c[j] = self._one_sample(e, 0.0)
        b, d = self._one_sample(np.zeros(n_state), 1.0)
        return a, b, c, d

    def _block_matrix(self, n: int) -> np.ndarray:
        """[[Obs, Toep], [A^n, Ctrl]] so that [y; s'] = M @ [s; x] for a block of n."""
        cached = self._blocks.get(n)
        if cached is not None:
            return cached
        a, b, c, d = self._a, self._b, self._c, self._d
        n_state = a.shape[0]
        powers = [np.eye(n_state)]
        for _ in range(n):
            powers.append(a @ powers[-1])
        obs = np.array([c @ powers[k] for k in range(n)])
        h = np.array([d] + [c @ powers[m - 1] @ b for m in range(1, n)])
        toep = np.zeros((n, n))
        for k in range(n):
            toep[k, : k + 1] = h[k::-1]
        ctrl = np.column_stack([powers[n - 1 - j] @ b for j in range(n)])
        m = np.block([[obs, toep], [powers[n], ctrl]])
        self._blocks[n] = m
        return m

    def reset(self) -> None:
        """Forget the state; the next block starts the filter again."""
        if self.steady_state_start:
            self._state = None
        else:
            self._state = np.zeros((2 * self._n_sections, self.n_channels))

    def initial_state(self, first_sample: np.ndarray) -> np.ndarray:
        """The sosfilt ``zi`` used before ``first_sample`` (n_sections, 2, n_channels)."""
        if not self.steady_state_start:
            return np.zeros((self._n_sections, 2, self.n_channels))
        first = np.asarray(first_sample, dtype=np.float64).reshape(1, 1, self.n_channels)
        return self._zi_unit[:, :, None] * first

    @property
    def zi(self) -> np.ndarray | None:
        """Current state in ``sosfilt`` layout, or None before the first block."""
        if self._state is None:
            return None
        return self._state.reshape(self._n_sections, 2, self.n_channels).copy()

    def set_zi(self, zi: np.ndarray) -> None:
        """Set the state, in ``sosfilt`` layout (n_sections, 2, n_channels)."""
        zi = np.asarray(zi, dtype=np.float64)
        if zi.shape != (self._n_sections, 2, self.n_channels):
            raise ValueError(
                f"zi must have shape {(self._n_sections, 2, self.n_channels)}, got {zi.shape}"
            )
        self._state = zi.reshape(-1, self.n_channels).copy()

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter one block of shape (n, n_channels) and return it filtered."""
        block = check_block(x, self.n_channels, "block")
        if block.shape[0] == 0:
            return block.copy()
        return self.run(block)

    def ensure_state(self, first_sample: np.ndarray) -> np.ndarray:
        """The current state (2 n_sections, n_channels), initialised from ``first_sample``."""
        if self._state is None:
            self._state = self.initial_state(first_sample).reshape(-1, self.n_channels)
        return self._state

    def _stacked(self, n: int) -> np.ndarray:
        """A reusable (2 n_sections + n, n_channels) buffer for [state; block]."""
        buffer = self._stack_buffers.get(n)
        if buffer is None:
            buffer = np.empty((2 * self._n_sections + n, self.n_channels))
            self._stack_buffers[n] = buffer
        return buffer

    def run(self, block: np.ndarray) -> np.ndarray:
        """`process` without input checks: ``block`` must be a finite (n >= 1, n_channels)."""
        n = block.shape[0]
        self.ensure_state(block[0])
        if n <= self.max_block_n:
            # [state; block] assembled in place (the same values np.concatenate gives).
            stacked = self._stacked(n)
            n_state = 2 * self._n_sections
            stacked[:n_state] = self._state
            stacked[n_state:] = block
            out = self._block_matrix(n).dot(stacked)
            self._state = out[n:]
            return out[:n]
        zi = self._state.reshape(self._n_sections, 2, self.n_channels)
        y, zf = signal.sosfilt(self.sos, block, axis=0, zi=zi)
        self._state = zf.reshape(-1, self.n_channels)
        return y


class ParallelSosFilters:
    """Several sos filters, each on its own input, run as one linear system.

    For blocks of up to ``max_block_n`` samples the block state-space matrices of the
    members are placed in one block-diagonal system, so filtering all inputs costs a single
    matrix product; longer blocks go through ``sosfilt`` member by member. The outputs of
    the members listed together in ``groups`` are summed (default: each member alone).
    The bank owns the state of all members; all start at rest unless `set_zi` is used.

    Args:
        sos_list: one (n_sections, 6) array per member.
        n_channels: columns of every input block.
        groups: lists of member indices; each member in exactly one group.
    """

    def __init__(self, sos_list: list[np.ndarray], n_channels: int, *,
                 groups: list[list[int]] | None = None, max_block_n: int = 128) -> None:
        if not sos_list:
            raise ValueError("need at least one filter")
        self.n_channels = int(n_channels)
        self._members = [
            StreamingSosFilter(sos, self.n_channels, steady_state_start=False,
                               max_block_n=max_block_n)
            for sos in sos_list
        ]
        m = len(self._members)
        self.groups = [list(g) for g in groups] if groups is not None else [[i] for i in range(m)]
        if sorted(i for g in self.groups for i in g) != list(range(m)):
            raise ValueError(f"groups must use each of the {m} members exactly once: {groups}")
        self.max_block_n = int(max_block_n)
        self._sizes = [2 * f.sos.shape[0] for f in self._members]
        self._offsets = np.concatenate(([0], np.cumsum(self._sizes))).astype(int).tolist()
        self._blocks: dict[int, np.ndarray] = {}
        self._stack_buffers: dict[int, np.ndarray] = {}
        self.reset()

    def reset(self) -> None:
        """All members at rest."""
        self._state = np.zeros((self._offsets[-1], self.n_channels))

    def set_zi(self, member: int, zi: np.ndarray) -> None:
        """Set one member's state, in ``sosfilt`` layout (n_sections, 2, n_channels)."""
        f = self._members[member]
        zi = np.asarray(zi, dtype=np.float64)
        if zi.shape != (f.sos.shape[0], 2, self.n_channels):
            raise ValueError(
                f"zi must have shape {(f.sos.shape[0], 2, self.n_channels)}, got {zi.shape}"
            )
        state = self._state.copy()
        state[self._offsets[member] : self._offsets[member + 1]] = zi.reshape(-1, self.n_channels)
        self._state = state

    def _block_matrix(self, n: int) -> np.ndarray:
        cached = self._blocks.get(n)
        if cached is not None:
            return cached
        m, g = len(self._members), len(self.groups)
        total_s = self._offsets[-1]
        big = np.zeros((g * n + total_s, total_s + m * n))
        group_of = {i: j for j, members in enumerate(self.groups) for i in members}
        for i, f in enumerate(self._members):
            size, s_off = self._sizes[i], self._offsets[i]
            blk = f._block_matrix(n)
            rows_y = slice(group_of[i] * n, (group_of[i] + 1) * n)
            rows_s = slice(g * n + s_off, g * n + s_off + size)
            cols_s = slice(s_off, s_off + size)
            cols_x = slice(total_s + i * n, total_s + (i + 1) * n)
            big[rows_y, cols_s] += blk[:n, :size]
            big[rows_y, cols_x] += blk[:n, size:]
            big[rows_s, cols_s] = blk[n:, :size]
            big[rows_s, cols_x] = blk[n:, size:]
        self._blocks[n] = big
        return big

    def run(self, *blocks: np.ndarray) -> np.ndarray:
        """Filter ``blocks[i]`` (each finite, (n, n_channels)) with member i.

        Returns the group outputs stacked: rows [j n, (j + 1) n) hold group j.
        """
        m = len(self._members)
        if len(blocks) != m:
            raise ValueError(f"expected {m} blocks, got {len(blocks)}")
        n = blocks[0].shape[0]
        if n <= self.max_block_n:
            # [state; block 0; block 1; ...] assembled in a reusable buffer (the values
            # np.concatenate gives, without its allocation and dispatch).
            total_s = self._offsets[-1]
            stacked = self._stack_buffers.get(n)
            if stacked is None:
                stacked = np.empty((total_s + m * n, self.n_channels))
                self._stack_buffers[n] = stacked
            stacked[:total_s] = self._state
            row = total_s
            for block in blocks:
                stacked[row : row + n] = block
                row += n
            out = self._block_matrix(n).dot(stacked)
            g = len(self.groups)
            self._state = out[g * n :]
            return out[: g * n]
        outputs = []
        for i, (f, block) in enumerate(zip(self._members, blocks)):
            f.set_zi(self._state[self._offsets[i] : self._offsets[i + 1]].reshape(
                -1, 2, self.n_channels))
            outputs.append(f.run(block))
        self._state = np.concatenate([f._state for f in self._members], axis=0)
        return np.concatenate(
            [sum((outputs[i] for i in group[1:]), outputs[group[0]]) for group in self.groups],
            axis=0,
        )


class RunningRms:
    """Sliding-window RMS per channel from a running sum of squares.

    A ring buffer holds the last ``window_n`` squared samples; each new sample adds its
    square and removes the one ``window_n`` samples older, so the cost per sample is
    constant. A block is handled at once with a cumulative sum of (new - dropped). To keep
    rounding from accumulating over long runs, the running sum is recomputed from the ring
    every ``resync_n`` samples. The window starts filled with zeros, so the first
    ``window_n - 1`` outputs ramp up.
    """

    def __init__(self, window_n: int, n_channels: int, *, resync_n: int | None = None) -> None:
        if window_n < 1:
            raise ValueError(f"window_n must be >= 1, got {window_n}")
        self.window_n = int(window_n)
        self.n_channels = int(n_channels)
        self.resync_n = int(resync_n) if resync_n is not None else 16 * self.window_n
        self.reset()

    def reset(self) -> None:
        """Empty the window (all zeros)."""
        self._ring = np.zeros((self.window_n, self.n_channels))
        self._head = 0  # index of the oldest sample in the ring
        self._sum = np.zeros(self.n_channels)
        self._since_resync = 0
        self._last = np.zeros(self.n_channels)

    @property
    def latest(self) -> np.ndarray:
        """RMS after the last processed sample, shape (n_channels,)."""
        return np.array(self._last, copy=True)

    def process(self, x: np.ndarray) -> np.ndarray:
        """Return the window RMS after each sample of the block (n, n_channels)."""
        block = check_block(x, self.n_channels, "block")
        if block.shape[0] == 0:
            return block.copy()
        return self.run(block)

    def run_last(self, block: np.ndarray) -> np.ndarray:
        """Like `run` but return only the RMS after the last sample, shape (n_channels,).

        Same state update, without the per-sample cumulative sum (the per-period fast path).
        """
        n = block.shape[0]
        w = self.window_n
        h = self._head
        end = h + n
        if n > w or end > w:
            return self.run(block)[-1]
        sq = block * block
        ring = self._ring
        total = self._sum + (sq - ring[h:end]).sum(axis=0)
        ring[h:end] = sq
        self._head = end % w
        self._since_resync += n
        if self._since_resync >= self.resync_n:
            self._sum = ring.sum(axis=0)
            self._since_resync = 0
        else:
            self._sum = total
        self._last = np.sqrt(np.maximum(total, 0.0) * (1.0 / w))
        return self._last.copy()

    def run(self, block: np.ndarray) -> np.ndarray:
        """`process` without input checks."""
        n = block.shape[0]
        w = self.window_n
        h = self._head
        sq = block * block
        ring = self._ring
        if n <= w:
            end = h + n
            if end <= w:
                delta = sq - ring[h:end]
                ring[h:end] = sq
            else:
                k = w - h
                delta = sq - np.concatenate((ring[h:], ring[: end - w]), axis=0)
                ring[h:] = sq[:k]
                ring[: end - w] = sq[k:]
        else:
            idx_old = (h + np.arange(w)) % w
            delta = sq - np.concatenate((ring[idx_old], sq[: n - w]), axis=0)
            ring[(h + np.arange(n - w, n)) % w] = sq[n - w :]
        self._head = (h + n) % w
        sums = np.cumsum(delta, axis=0)
        sums += self._sum
        self._since_resync += n
        if self._since_resync >= self.resync_n:
            self._sum = ring.sum(axis=0)
            self._since_resync = 0
        else:
            self._sum = sums[-1].copy()
        rms = np.sqrt(np.maximum(sums, 0.0, out=sums) * (1.0 / w), out=sums)
        self._last = rms[-1].copy()
        return rms


class NormalStream:
    """Standard normal numbers from a generator, drawn ahead in blocks.

    ``take(n, k)`` returns the next n x k values in C order: the numbers a
    ``rng.standard_normal((n, k))`` call would return at that point, because a
    ``Generator`` gives the same sequence however the draws are split. Nothing else may
    draw from ``rng`` while the stream is in use (``rng`` is ahead of what was taken).
    One large draw per block replaces a small draw per call (the per-period fast path).
    The returned array is a view of the block: read it, do not write to it.
    """

    def __init__(self, rng: np.random.Generator, block_n: int = 4096) -> None:
        self.block_n = int(block_n)
        self.reset(rng)

    def reset(self, rng: np.random.Generator) -> None:
        """Draw from ``rng`` from now on (its next number is the stream's next)."""
        self.rng = rng
        self._values = np.empty(0)
        self._at = 0

    def take(self, n: int, k: int) -> np.ndarray:
        size = n * k
        at = self._at
        if at + size > self._values.size:
            fresh = self.rng.standard_normal(max(self.block_n, size))
            self._values = np.concatenate((self._values[at:], fresh)) if at < self._values.size else fresh
            at = 0
        self._at = at + size
        return self._values[at : at + size].reshape(n, k)


def ar1_sos(alpha: float, gain: float) -> np.ndarray:
    """y[k] = alpha y[k-1] + gain x[k] as a one-section sos."""
    return np.array([[gain, 0.0, 0.0, 1.0, -alpha, 0.0]])
