"""Rerun recording of trials: signals are buffered during a trial and sent as columns.

One `rr.log` call costs about 100 us here while `send_columns` sends 10,000 points in
about 2 ms, so nothing logs per step: a bench trial returns its signals as arrays, and an
env given ``recording="FILE.rrd"`` fills an `EpisodeRecording` (a few list appends per
step) that sends each episode as columns when the next one starts or the env closes.

Entity layout: ``<prefix>/<signal>`` for scalars (one entity per column of a
multi-column signal, named by its labels), ``<prefix>/bodies/<name>`` for 3-D
transforms. Time lives on the ``time`` timeline (seconds) and the ``step`` sequence.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

#: The address the spawned viewer's gRPC server listens on: this machine only. (rerun's own
#: ``spawn`` binds 0.0.0.0, every interface; to share a viewer on a network, start
#: ``rerun --bind 0.0.0.0`` yourself, an explicit choice.)
VIEWER_BIND = "127.0.0.1"
#: The viewer's port (rerun's default).
VIEWER_PORT = 9876


def viewer_command(port: int = VIEWER_PORT, bind: str = VIEWER_BIND) -> list[str]:
    """The command line of the viewer `Recorder(spawn=True)` starts, listening on `bind`:`port`."""
    executable = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    return [executable, "--bind", bind, "--port", str(port), "--memory-limit", "75%"]


def spawn_viewer(port: int = VIEWER_PORT, bind: str = VIEWER_BIND) -> subprocess.Popen:
    """Start a Rerun viewer bound to `bind` (loopback), detached from our session and signals.

    If a viewer already listens on `port`, the new one exits and the existing one is used.
    Raises OSError (FileNotFoundError) when no ``rerun`` executable is found.
    """
    return subprocess.Popen(viewer_command(port, bind), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True,
                            env={**os.environ, "RERUN_APP_ONLY": "true"})


@dataclass
class SignalBuffer:
    """Per-step samples of named signals for one trial.

    `add(time_s, **signals)` appends one sample of every named signal; each signal
    keeps the same shape from step to step. `labels` names the columns of a
    vector-valued signal (e.g. ``force_n=("thumb", "index", "middle")``).
    """

    labels: dict[str, Sequence[str]] = field(default_factory=dict)
    time_s: list[float] = field(default_factory=list)
    samples: dict[str, list] = field(default_factory=dict)

    def add(self, time_s: float, **signals: float | np.ndarray) -> None:
        self.time_s.append(float(time_s))
        for name, value in signals.items():
            self.samples.setdefault(name, []).append(value)

    def as_arrays(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Times (n,) and each signal as an (n,) or (n, k) float array."""
        arrays = {k: np.asarray(v, dtype=np.float64) for k, v in self.samples.items()}
        for name, array in arrays.items():
            if len(array) != len(self.time_s):
                raise ValueError(f"signal {name!r} has {len(array)} samples, times have {len(self.time_s)}")
        return np.asarray(self.time_s, dtype=np.float64), arrays

    def __len__(self) -> int:
        return len(self.time_s)


class Recorder:
    """Writes trials to a Rerun recording: a file (`path`), a viewer (`spawn`), or nothing.

    A disabled recorder (neither given) does no work at all, so callers may call it
    unconditionally. Uses its own `RecordingStream`, never rerun's global one. A spawned
    viewer listens on 127.0.0.1 only (`VIEWER_BIND`).
    """

    def __init__(self, path: str | Path | None = None, spawn: bool = False,
                 application_id: str = "hapticsim") -> None:
        self.path = Path(path) if path is not None else None
        self.enabled = self.path is not None or spawn
        self._stream = None
        if not self.enabled:
            return
        import rerun as rr

        self._rr = rr
        self._stream = rr.RecordingStream(application_id)
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream.save(str(self.path))
        if spawn:
            try:
                spawn_viewer(VIEWER_PORT)
            except OSError as exc:  # no viewer binary: keep the file, or say so
                if self.path is None:
                    raise OSError(f"cannot spawn the Rerun viewer: {exc}") from exc
            else:
                if self.path is None:
                    self._stream.connect_grpc(f"rerun+http://{VIEWER_BIND}:{VIEWER_PORT}/proxy")

    def send_signals(self, prefix: str, time_s: np.ndarray, signals: dict[str, np.ndarray],
                     labels: dict[str, Sequence[str]] | None = None) -> None:
        """Send each signal as a column of scalars under ``prefix/<name>[/<label>]``.

        A signal named ``pose/<body>`` holds (n, 7) rows of position [m] and quaternion
        (w, x, y, z) and is sent as a 3-D transform under ``prefix/bodies/<body>``.
        """
        if not self.enabled:
            return
        rr = self._rr
        time_s = np.asarray(time_s, dtype=np.float64)
        poses = {k: v for k, v in signals.items() if k.startswith("pose/")}
        for key, pose in poses.items():
            pose = np.asarray(pose, dtype=np.float64)
            self.send_transforms(f"{prefix}/bodies/{key[5:]}", time_s, pose[:, :3], pose[:, 3:7])
        signals = {k: v for k, v in signals.items() if not k.startswith("pose/")}
        indexes = [rr.TimeColumn("time", duration=time_s),
                   rr.TimeColumn("step", sequence=np.arange(len(time_s)))]
        labels = labels or {}
        for name, values in signals.items():
            values = np.asarray(values, dtype=np.float64)
            if values.ndim == 1:
                self._stream.send_columns(f"{prefix}/{name}", indexes=indexes,
                                          columns=rr.Scalars.columns(scalars=values))
                continue
            names = labels.get(name) or [str(i) for i in range(values.shape[1])]
            if len(names) != values.shape[1]:
                raise ValueError(f"signal {name!r} has {values.shape[1]} columns but {len(names)} labels")
            for column, label in enumerate(names):
                self._stream.send_columns(f"{prefix}/{name}/{label}", indexes=indexes,
                                          columns=rr.Scalars.columns(scalars=values[:, column]))

    def send_buffer(self, prefix: str, buffer: SignalBuffer) -> None:
        """Send everything a `SignalBuffer` holds."""
        if not self.enabled or len(buffer) == 0:
            return
        time_s, arrays = buffer.as_arrays()
        self.send_signals(prefix, time_s, arrays, buffer.labels)

    def send_transforms(self, entity: str, time_s: np.ndarray, position_m: np.ndarray,
                        quat_wxyz: np.ndarray) -> None:
        """Send a body's 3-D pose over time (MuJoCo quaternions are w, x, y, z)."""
        if not self.enabled:
            return
        rr = self._rr
        quat_xyzw = np.asarray(quat_wxyz, dtype=np.float64)[:, [1, 2, 3, 0]]
        self._stream.send_columns(
            entity,
            indexes=[rr.TimeColumn("time", duration=np.asarray(time_s, dtype=np.float64))],
            columns=rr.Transform3D.columns(translation=np.asarray(position_m, dtype=np.float64),
                                           quaternion=quat_xyzw),
        )

    def close(self) -> None:
        """Flush and close the recording (safe to call twice)."""
        if self._stream is not None:
            self._stream.flush()
            self._stream.disconnect()
            self._stream = None
            self.enabled = False


class EpisodeRecording:
    """Per-episode Rerun logging for an env: ``<prefix>/episode_<k>/<signal>``.

    `add(time_s, **signals)` buffers one step; `next_episode()` sends the buffered
    episode (if any) and starts the next; `close()` sends the last one and closes the
    file. With `path=None` every call is a no-op, so an env calls it unconditionally.
    """

    def __init__(self, path: str | Path | None, prefix: str,
                 labels: dict[str, Sequence[str]] | None = None) -> None:
        self.recorder = Recorder(path)
        self.prefix = prefix
        self.labels = dict(labels or {})
        self.episode = -1
        self.buffer = SignalBuffer(self.labels)

    @property
    def enabled(self) -> bool:
        return self.recorder.enabled

    def add(self, time_s: float, **signals: float | np.ndarray) -> None:
        if self.recorder.enabled:
            self.buffer.add(time_s, **signals)

    def next_episode(self) -> None:
        self._send()
        self.episode += 1

    def close(self) -> None:
        self._send()
        self.recorder.close()

    def _send(self) -> None:
        if self.recorder.enabled and len(self.buffer):
            self.recorder.send_buffer(f"{self.prefix}/episode_{max(self.episode, 0)}", self.buffer)
        self.buffer = SignalBuffer(self.labels)
