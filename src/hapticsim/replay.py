"""Recorded runs: the stream file every run can save, and a `Plant` that plays one back.

A *stream* is what crossed the `Plant` seam in one run, per control tick: the frame the
plant returned and the command it applied (after clamping), plus named loop signals
(e.g. the AR10's F_ref, sigma_input and gains). Sim, hardware and replay runs write the
same file, so a controller can be evaluated offline on any of them.

File format (schema 1): one ``.npz`` (zip of ``.npy`` arrays, no pickled objects):

- ``meta``: a 0-d unicode array holding JSON: ``format`` ("hapticsim-stream"),
  ``schema`` (1), ``system`` (e.g. "ar10"), ``control_dt_s``, ``n_ticks``, ``complete``
  (false when the run was interrupted: the ticks written are kept), ``hapticsim_version``,
  ``created_utc``, ``fields`` (every array's name -> unit and per-tick shape),
  ``device`` (constants of the plant, e.g. joint ranges) and ``provenance`` (what run
  wrote it: backend, controller, seed, protocol settings).
- ``frame/<field>``: (n_ticks + 1, ...) the frame's fields; row 0 is read at reset,
  row k + 1 at the end of tick k.
- ``command/<field>``: (n_ticks, ...) the command applied in tick k.
- ``signal/<name>``: (n_ticks, ...) loop signals of tick k.

Floats are float64, so a replay reproduces a deterministic loop bit for bit. A per-system
`StreamCodec` turns that system's frame and command types into fields and back.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import zipfile
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Generic, Mapping, Protocol, TypeVar

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.plant import PlantStatus

STREAM_FORMAT = "hapticsim-stream"
STREAM_SCHEMA = 1
#: Fault a `ReplayPlant` reports once its last recorded frame has been returned.
END_OF_RECORDING = "end_of_recording"

#: The backends an env can run on (hardware joins them with its own issue).
ENV_BACKENDS: tuple[str, ...] = ("sim", "replay")


def env_replays(backend: str, stream: str | Path | None, render_mode: str | None) -> bool:
    """Check an env's backend options; True when it is to replay the stream file `stream`.

    ``backend="replay"`` needs ``stream=`` and draws nothing; ``backend="sim"`` takes no
    ``stream=`` (a stream to write is ``stream_out=``). Every env checks the same way.
    """
    if backend not in ENV_BACKENDS:
        raise ConfigError(f"backend {backend!r} is not available in this version; valid: {', '.join(ENV_BACKENDS)}")
    if backend == "replay":
        if stream is None:
            raise ConfigError("backend='replay' needs stream='FILE.npz' (a recorded run)")
        if render_mode is not None:
            raise ConfigError("render_mode needs backend='sim' (a replay has no scene to draw)")
        return True
    if stream is not None:
        raise ConfigError("stream= is the recording of backend='replay'; use stream_out= to save one")
    return False

FrameT = TypeVar("FrameT")
CommandT = TypeVar("CommandT")


class StreamCodec(Protocol[FrameT, CommandT]):
    """How one system's frame and command types become named fields and back.

    Attributes:
        system: the system's registry name ("ar10").
        frame_units, command_units: field name -> unit (e.g. "N", "rad", "s", "1").
    """

    system: str
    frame_units: Mapping[str, str]
    command_units: Mapping[str, str]

    def encode_frame(self, frame: FrameT) -> dict[str, Any]:
        """Field name -> value (a number, an array or a string) of one frame."""

    def decode_frame(self, fields: Mapping[str, Any]) -> FrameT:
        """The frame whose `encode_frame` gave `fields`."""

    def encode_command(self, command: CommandT) -> dict[str, Any]:
        """Field name -> value of one command."""

    def decode_command(self, fields: Mapping[str, Any]) -> CommandT:
        """The command whose `encode_command` gave `fields`."""


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hapticsim")
    except PackageNotFoundError:  # a source tree that is not installed
        return "0.0.0+unknown"


class StreamWriter(Generic[FrameT, CommandT]):
    """Fills a stream tick by tick and writes it atomically.

    `start(frame)` takes the frame read at reset; `tick(command, frame, **signals)` one
    control tick (the command applied, the frame read after it, the loop signals). The
    file is rewritten through a temporary file and `os.replace` every `flush_every` ticks
    (default 1500, 30 s at 50 Hz) and by `close` (also on an exception, marked
    incomplete, when used as a context manager), so an interrupted run leaves the last
    complete write, never a torn file. Cost on the AR10: about 10 us a tick (1 % of a
    control period) and 20 ms a write for a 30 s trial (90 kB). With ``path=None`` nothing is written and the arrays stay in memory
    (`arrays()`), e.g. for comparing a replayed run with its recording.

    Args:
        path: the .npz file to write, or None.
        codec: the system's `StreamCodec`.
        control_dt_s: the plant's control period [s].
        signal_units: name -> unit of every loop signal `tick` is given.
        device, provenance: JSON-serialisable dicts stored in ``meta``.
    """

    def __init__(self, path: str | Path | None, codec: StreamCodec, control_dt_s: float,
                 signal_units: Mapping[str, str] | None = None, device: Mapping[str, Any] | None = None,
                 provenance: Mapping[str, Any] | None = None, flush_every: int = 1500) -> None:
        self.path = Path(path) if path is not None else None
        self.codec = codec
        self.control_dt_s = float(control_dt_s)
        self.signal_units = dict(signal_units or {})
        self.device = dict(device or {})
        self.provenance = dict(provenance or {})
        self.flush_every = max(1, int(flush_every))
        self._rows: dict[str, list] = {}
        self._started = False
        self._closed = False
        self.n_ticks = 0

    def start(self, frame: FrameT) -> None:
        """Begin the stream with the frame read at reset (drops anything before)."""
        self._rows = {f"frame/{k}": [v] for k, v in self.codec.encode_frame(frame).items()}
        self._rows.update({f"command/{k}": [] for k in self.codec.command_units})
        self._rows.update({f"signal/{k}": [] for k in self.signal_units})
        self._started = True
        self.n_ticks = 0

    def tick(self, command: CommandT, frame: FrameT, **signals: Any) -> None:
        """One control tick: the command applied, the frame read after it, its signals."""
        if not self._started:
            raise RuntimeError("StreamWriter.tick before start(frame)")
        if set(signals) != set(self.signal_units):
            raise ValueError(f"signals {sorted(signals)} differ from the declared ones "
                             f"{sorted(self.signal_units)}")
        rows = self._rows
        for key, value in self.codec.encode_command(command).items():
            rows[f"command/{key}"].append(value)
        for key, value in self.codec.encode_frame(frame).items():
            rows[f"frame/{key}"].append(value)
        for key, value in signals.items():  # copied: a controller may reuse its output buffer
            rows[f"signal/{key}"].append(np.array(value, copy=True))
        self.n_ticks += 1
        if self.path is not None and self.n_ticks % self.flush_every == 0:
            self.flush()

    def arrays(self) -> dict[str, np.ndarray]:
        """Every field stacked over ticks (see the module docstring)."""
        # An empty column (no tick yet) has shape (0,); strings become a unicode array.
        arrays = {key: np.asarray(values) for key, values in self._rows.items()}
        return arrays

    def meta(self, complete: bool) -> dict[str, Any]:
        """The JSON metadata entry for the current contents."""
        arrays = self.arrays()
        units = {**{f"frame/{k}": u for k, u in self.codec.frame_units.items()},
                 **{f"command/{k}": u for k, u in self.codec.command_units.items()},
                 **{f"signal/{k}": u for k, u in self.signal_units.items()}}
        fields = {key: {"unit": units.get(key, "1"), "shape": list(array.shape[1:])}
                  for key, array in arrays.items()}
        return {"format": STREAM_FORMAT, "schema": STREAM_SCHEMA, "system": self.codec.system,
                "control_dt_s": self.control_dt_s, "n_ticks": self.n_ticks, "complete": bool(complete),
                "hapticsim_version": _version(),
                "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                "fields": fields, "device": self.device, "provenance": self.provenance}

    def flush(self, complete: bool = False) -> None:
        """Write what is there now, atomically (temporary file, then `os.replace`)."""
        if self.path is None or not self._started:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(self.meta(complete))), **self.arrays())
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)

    def close(self, complete: bool = True) -> None:
        """Write the stream (marked complete unless told otherwise); safe to call twice."""
        if not self._closed:
            self.flush(complete=complete)
            self._closed = True

    def __enter__(self) -> "StreamWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(complete=exc_type is None)


@dataclass(frozen=True)
class RecordedStream:
    """A stream read back: its metadata and its arrays (see the module docstring)."""

    path: Path
    meta: dict[str, Any]
    frames: dict[str, np.ndarray] = field(repr=False)
    commands: dict[str, np.ndarray] = field(repr=False)
    signals: dict[str, np.ndarray] = field(repr=False)

    @property
    def system(self) -> str:
        return str(self.meta["system"])

    @property
    def n_ticks(self) -> int:
        return int(self.meta["n_ticks"])

    @property
    def control_dt_s(self) -> float:
        return float(self.meta["control_dt_s"])

    def frame_fields(self, row: int) -> dict[str, Any]:
        return {k: v[row] for k, v in self.frames.items()}

    def command_fields(self, row: int) -> dict[str, Any]:
        return {k: v[row] for k, v in self.commands.items()}


def stream_file_name(key: str) -> str:
    """A file name for the stream of the run `key` (e.g. a bench trial's key): the key made
    file-name safe (runs of other characters than letters, digits, ``_.-`` become ``-``),
    plus 8 hex digits of its SHA-1, so that two keys never share a file, and ``.npz``."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "-", key).strip("-.")[:160]
    return f"{safe}_{hashlib.sha1(key.encode()).hexdigest()[:8]}.npz"


def _bad(path: Path, why: str) -> ConfigError:
    return ConfigError(f"{path} is not a readable hapticsim stream file ({why})")


def read_stream(path: str | Path, system: str | None = None) -> RecordedStream:
    """Read a stream file; ConfigError naming the problem for a missing, truncated,
    corrupt or other-system file."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"stream file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except ValueError:  # numpy's reading of a file that is no .npy/.npz at all
        raise _bad(path, "not an .npz archive") from None
    except (zipfile.BadZipFile, OSError, EOFError, KeyError) as exc:
        raise _bad(path, f"{type(exc).__name__}: {exc}") from None
    if "meta" not in arrays:
        raise _bad(path, "no 'meta' entry")
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (json.JSONDecodeError, TypeError) as exc:
        raise _bad(path, f"metadata is not JSON: {exc}") from None
    if not isinstance(meta, dict) or meta.get("format") != STREAM_FORMAT:
        raise _bad(path, f"format is not {STREAM_FORMAT!r}")
    if meta.get("schema") != STREAM_SCHEMA:
        raise _bad(path, f"schema {meta.get('schema')!r}; this version reads schema {STREAM_SCHEMA}")
    if system is not None and meta.get("system") != system:
        raise ConfigError(f"{path} holds a {meta.get('system')!r} stream; expected {system!r}")
    parts: dict[str, dict[str, np.ndarray]] = {"frame": {}, "command": {}, "signal": {}}
    for key, array in arrays.items():
        kind, _, name = key.partition("/")
        if kind not in parts or not name:
            raise _bad(path, f"unexpected entry {key!r}")
        parts[kind][name] = array
    n = meta.get("n_ticks")
    if not isinstance(n, int) or n < 0 or not math.isfinite(float(meta.get("control_dt_s", math.nan))):
        raise _bad(path, "metadata lacks n_ticks or control_dt_s")
    for kind, rows in (("frame", n + 1), ("command", n), ("signal", n)):
        for name, array in parts[kind].items():
            if len(array) != rows:
                raise _bad(path, f"{kind}/{name} has {len(array)} rows, expected {rows}")
    if not parts["frame"]:
        raise _bad(path, "no frame fields")
    return RecordedStream(path, meta, parts["frame"], parts["command"], parts["signal"])


class ReplayEnded(RuntimeError):
    """`step` was called after the recording's last frame."""


class ReplayPlant(Generic[FrameT, CommandT]):
    """A `Plant` that plays a recorded stream's frames back, open loop, to any controller.

    `reset` returns the first recorded frame; `apply` keeps the command it is given (in
    `applied`) and returns it; `step` returns the next recorded frame whatever was
    applied. Once the last frame has been returned `status()` reports
    ``end_of_recording`` and a further `step` raises `ReplayEnded`. There is no truth.
    """

    truth = None

    def __init__(self, stream: RecordedStream, codec: StreamCodec[FrameT, CommandT]) -> None:
        if stream.system != codec.system:
            raise ConfigError(f"{stream.path} holds a {stream.system!r} stream; expected {codec.system!r}")
        self.stream = stream
        self.codec = codec
        self.control_dt_s = stream.control_dt_s
        self.tick = 0
        self.applied: list[CommandT] = []

    @property
    def at_end(self) -> bool:
        return self.tick >= self.stream.n_ticks

    def reset(self, seed: int | None = None) -> FrameT:
        """Back to the first recorded frame (`seed` is ignored: a recording has no noise to draw)."""
        self.tick = 0
        self.applied = []
        return self.codec.decode_frame(self.stream.frame_fields(0))

    def apply(self, command: CommandT) -> CommandT:
        self.applied.append(command)
        return command

    def step(self) -> FrameT:
        if self.at_end:
            raise ReplayEnded(f"{self.stream.path}: all {self.stream.n_ticks} recorded ticks were played")
        self.tick += 1
        return self.codec.decode_frame(self.stream.frame_fields(self.tick))

    def recorded_command(self, tick: int | None = None) -> CommandT:
        """The command the recorded run applied in `tick` (default: the current one)."""
        return self.codec.decode_command(self.stream.command_fields(self.tick if tick is None else tick))

    def recorded_signal(self, name: str, tick: int | None = None) -> Any:
        """Loop signal `name` of the recorded run in `tick` (default: the current one)."""
        if name not in self.stream.signals:
            raise ConfigError(f"{self.stream.path} records no signal {name!r}; "
                              f"recorded: {', '.join(sorted(self.stream.signals)) or 'none'}")
        return self.stream.signals[name][self.tick if tick is None else tick]

    def status(self) -> PlantStatus:
        return PlantStatus(faults=(END_OF_RECORDING,) if self.at_end else ())

    def close(self) -> None:
        pass
