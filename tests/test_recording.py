"""A Rerun file is written, verifies with `rerun rrd verify`, and holds the expected entities."""

import subprocess

import numpy as np
import pytest

from conftest import rerun_cli
from hapticsim.recording import Recorder, SignalBuffer

RERUN = rerun_cli()


def write_sample(path):
    buffer = SignalBuffer(labels={"force_n": ("thumb", "index", "middle")})
    for step in range(500):
        buffer.add(step * 0.02, force_n=np.full(3, 0.01 * step), sigma=np.sin(step / 10),
                   **{"pose/object": np.array([0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0])})
    recorder = Recorder(path)
    recorder.send_buffer("ar10/trial_0", buffer)
    recorder.close()


def test_disabled_recorder_does_nothing(tmp_path):
    recorder = Recorder()
    assert not recorder.enabled
    recorder.send_signals("x", np.arange(3.0), {"a": np.arange(3.0)})
    recorder.close()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(RERUN is None, reason="rerun CLI not on PATH")
def test_rrd_verifies_and_has_entities(tmp_path):
    path = tmp_path / "trial.rrd"
    write_sample(path)
    verify = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([RERUN, "rrd", "print", "-v", str(path)], capture_output=True, text=True)
    for entity in ("ar10/trial_0/force_n/thumb", "ar10/trial_0/force_n/middle",
                   "ar10/trial_0/sigma", "ar10/trial_0/bodies/object"):
        assert entity in printed.stdout


def test_buffer_rejects_ragged_signals():
    buffer = SignalBuffer()
    buffer.add(0.0, a=1.0)
    buffer.add(0.1)
    with pytest.raises(ValueError, match="'a' has 1 samples"):
        buffer.as_arrays()
