"""The stream file and the replay plant (hapticsim.replay): format, safety, errors, no MuJoCo."""

import re
import json
import subprocess
import sys
from dataclasses import dataclass

import numpy as np
import pytest

from hapticsim.errors import ConfigError
from hapticsim.plant import Plant
from hapticsim.replay import (END_OF_RECORDING, STREAM_SCHEMA, ReplayEnded, ReplayPlant, StreamWriter,
                              read_stream)


@dataclass(frozen=True)
class ToyFrame:
    time_s: float
    position_m: np.ndarray


@dataclass(frozen=True)
class ToyCommand:
    force_n: float


class ToyCodec:
    system = "toy"
    frame_units = {"time_s": "s", "position_m": "m"}
    command_units = {"force_n": "N"}

    def encode_frame(self, frame):
        return {"time_s": frame.time_s, "position_m": frame.position_m}

    def decode_frame(self, fields):
        return ToyFrame(float(fields["time_s"]), np.array(fields["position_m"]))

    def encode_command(self, command):
        return {"force_n": command.force_n}

    def decode_command(self, fields):
        return ToyCommand(float(fields["force_n"]))


def frame(k):
    return ToyFrame(0.01 * k, np.array([np.sin(k), np.cos(k) / 3.0]))


def write_toy(path, ticks=7, **kwargs):
    writer = StreamWriter(path, ToyCodec(), 0.01, {"gain": "1"}, device={"range_m": [0, 1]},
                          provenance={"seed": 3}, **kwargs)
    writer.start(frame(0))
    for k in range(ticks):
        writer.tick(ToyCommand(k / 7.0), frame(k + 1), gain=np.array([k, 2.0 * k]))
    return writer


def test_round_trip_gives_identical_arrays_and_documented_metadata(tmp_path):
    path = tmp_path / "toy.npz"
    writer = write_toy(path)
    writer.close()
    stream = read_stream(path, system="toy")
    assert stream.n_ticks == 7 and stream.control_dt_s == 0.01
    assert np.array_equal(stream.frames["position_m"], np.array([frame(k).position_m for k in range(8)]))
    assert np.array_equal(stream.frames["time_s"], [frame(k).time_s for k in range(8)])
    assert np.array_equal(stream.commands["force_n"], [k / 7.0 for k in range(7)])
    assert np.array_equal(stream.signals["gain"], [[k, 2.0 * k] for k in range(7)])
    meta = stream.meta
    assert meta["schema"] == STREAM_SCHEMA and meta["system"] == "toy" and meta["complete"] is True
    assert meta["fields"]["frame/position_m"] == {"unit": "m", "shape": [2]}
    assert meta["fields"]["command/force_n"]["unit"] == "N"
    assert meta["device"] == {"range_m": [0, 1]} and meta["provenance"] == {"seed": 3}
    assert "hapticsim_version" in meta and "created_utc" in meta


def test_an_interrupted_run_keeps_what_finished(tmp_path):
    path = tmp_path / "cut.npz"
    with pytest.raises(KeyboardInterrupt):
        with write_toy(path, ticks=5):
            raise KeyboardInterrupt
    stream = read_stream(path)
    assert stream.n_ticks == 5 and stream.meta["complete"] is False
    # Periodic flushes: before close, the file holds the last multiple of flush_every.
    writer = write_toy(tmp_path / "flushed.npz", ticks=7, flush_every=3)
    assert read_stream(tmp_path / "flushed.npz").n_ticks == 6
    writer.close()
    assert read_stream(tmp_path / "flushed.npz").n_ticks == 7
    assert not list(tmp_path.glob(".*.tmp")), "temporary files are renamed away"


def test_replay_plant_plays_frames_open_loop_and_reports_the_end(tmp_path):
    write_toy(tmp_path / "toy.npz", ticks=3).close()
    plant = ReplayPlant(read_stream(tmp_path / "toy.npz"), ToyCodec())
    assert isinstance(plant, Plant) and plant.truth is None
    first = plant.reset(seed=1)
    assert first.time_s == frame(0).time_s
    seen = []
    for k in range(3):
        assert plant.apply(ToyCommand(-k)) == ToyCommand(-k)
        assert plant.recorded_command() == ToyCommand(k / 7.0)
        seen.append(plant.step())
        assert plant.status().healthy == (k < 2)
    assert [f.time_s for f in seen] == [frame(k).time_s for k in (1, 2, 3)]
    assert plant.status().faults == (END_OF_RECORDING,)
    assert plant.applied == [ToyCommand(0), ToyCommand(-1), ToyCommand(-2)]
    with pytest.raises(ReplayEnded):
        plant.step()


def test_missing_truncated_corrupt_and_wrong_system_files_give_one_clear_error(tmp_path):
    good = tmp_path / "toy.npz"
    write_toy(good).close()
    with pytest.raises(ConfigError, match="does not exist"):
        read_stream(tmp_path / "absent.npz")
    (tmp_path / "cut.npz").write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(ConfigError, match="not a readable hapticsim stream file"):
        read_stream(tmp_path / "cut.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(ConfigError, match="not an .npz archive"):
        read_stream(tmp_path / "text.npz")
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    with pytest.raises(ConfigError, match="no 'meta' entry"):
        read_stream(tmp_path / "other.npz")
    with pytest.raises(ConfigError, match="holds a 'toy' stream; expected 'ar10'"):
        read_stream(good, system="ar10")
    arrays = dict(np.load(good))
    arrays["frame/time_s"] = arrays["frame/time_s"][:-2]
    np.savez(tmp_path / "ragged.npz", **arrays)
    with pytest.raises(ConfigError, match="frame/time_s has 6 rows, expected 8"):
        read_stream(tmp_path / "ragged.npz")
    meta = json.loads(str(arrays["meta"]))
    meta["schema"] = 99
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "future.npz", **arrays)
    with pytest.raises(ConfigError, match="schema 99"):
        read_stream(tmp_path / "future.npz")


def test_tick_rejects_undeclared_signals(tmp_path):
    writer = StreamWriter(None, ToyCodec(), 0.01, {"gain": "1"})
    writer.start(frame(0))
    with pytest.raises(ValueError, match="differ from the declared"):
        writer.tick(ToyCommand(0.0), frame(1), gain=1.0, extra=2.0)


def test_replay_modules_import_no_mujoco():
    code = ("import sys, hapticsim.replay, hapticsim.systems.ar10.stream; "
            "print('mujoco' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


@pytest.mark.parametrize("backend, stream, render_mode, message", [
    ("hw", None, None, "valid: sim, replay"),
    ("replay", None, None, "needs stream="),
    ("replay", "t.npz", "rgb_array", "render_mode needs backend='sim'"),
    ("sim", "t.npz", None, "use stream_out="),
])
def test_env_backend_options_are_refused_with_the_valid_choice(backend, stream, render_mode, message):
    from hapticsim.replay import env_replays

    with pytest.raises(ConfigError, match=re.escape(message)):
        env_replays(backend, stream, render_mode)


def test_env_backend_options_that_work_say_whether_to_replay():
    from hapticsim.replay import env_replays

    assert env_replays("replay", "t.npz", None) is True
    assert env_replays("sim", None, "rgb_array") is False
