"""The bench runner: results appended per trial, resume, and no finished trial lost on Ctrl-C."""

import functools
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from hapticsim.bench.runner import TrialResult, make_trials, read_results, run_trials


def square_trial(trial, want_signals):
    if trial.case_dict.get("fail"):
        raise RuntimeError("boom")
    value = float(trial.seed) ** 2 + trial.case_dict["x"]
    t = np.arange(5) * 0.1
    return TrialResult(metrics={"value": value}, signals={"v": t * value} if want_signals else None,
                       time_s=t)


def payload_trial(scale, trial, want_signals):
    """A trial whose result carries data for the caller (a partial of it is pickled)."""
    if trial.case_dict.get("fail"):
        raise RuntimeError("boom")
    return TrialResult(metrics={"n": 3.0}, data=np.full(3, scale * trial.seed))


def grid(seeds=3):
    return make_trials("toy", ["a", "b"], [{"x": 1}, {"x": 2}], range(seeds))


def test_results_file_has_one_record_per_trial(tmp_path):
    out = tmp_path / "r.jsonl"
    records = run_trials(grid(), square_trial, out=out, jobs=2, progress=False)
    on_disk = read_results(out)
    assert len(records) == len(on_disk) == 12
    assert {r["key"] for r in on_disk} == {t.key for t in grid()}
    first = on_disk[0]
    assert first["schema"] == 1 and first["status"] == "ok"
    assert set(first) >= {"key", "system", "controller", "case", "seed", "metrics", "wall_s"}
    by_key = {r["key"]: r for r in on_disk}
    for trial in grid():
        assert by_key[trial.key]["metrics"]["value"] == trial.seed ** 2 + trial.case_dict["x"]


@pytest.mark.parametrize("jobs", [1, 2])
def test_on_result_gets_each_finished_trials_data_in_this_process(jobs):
    trials = make_trials("toy", ["a"], [{"x": 1}, {"x": 2, "fail": True}], range(4))
    got = {}
    records = run_trials(trials, functools.partial(payload_trial, 2.0), jobs=jobs, progress=False,
                         on_result=lambda trial, result: got.__setitem__(trial.key, result.data))
    ok = [t for t in trials if not t.case_dict.get("fail")]
    assert set(got) == {t.key for t in ok}  # failed trials have no result
    for trial in ok:
        np.testing.assert_array_equal(got[trial.key], np.full(3, 2.0 * trial.seed))
    assert sum(r["status"] == "error" for r in records) == 4
    assert all("data" not in r for r in records)  # the payload is not written to the results file


def test_resume_runs_only_missing_trials(tmp_path):
    out = tmp_path / "r.jsonl"
    run_trials(grid(seeds=2), square_trial, out=out, jobs=1, progress=False)
    with out.open("a") as fh:  # a torn line, as a crash mid-write leaves it
        fh.write('{"schema": 1, "key": "tor')
    records = run_trials(grid(seeds=3), square_trial, out=out, jobs=1, resume=True, progress=False)
    assert len(records) == 12
    assert len(read_results(out)) == 12  # 8 kept + 4 new; the torn line is ignored


def test_existing_file_without_resume_is_refused(tmp_path):
    out = tmp_path / "r.jsonl"
    out.write_text("")
    with pytest.raises(FileExistsError, match="--resume"):
        run_trials(grid(), square_trial, out=out, progress=False)


def test_failing_trial_is_recorded_and_retried_on_resume(tmp_path):
    out = tmp_path / "r.jsonl"
    trials = make_trials("toy", ["a"], [{"x": 1, "fail": True}, {"x": 2}], [0])
    records = run_trials(trials, square_trial, out=out, jobs=1, progress=False)
    assert sorted(r["status"] for r in records) == ["error", "ok"]
    assert "boom" in next(r for r in records if r["status"] == "error")["error"]
    again = run_trials(trials, square_trial, out=out, jobs=1, resume=True, progress=False)
    assert sum(r["status"] == "error" for r in again) == 1  # only the failing one re-ran


GATED_SCRIPT = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    from hapticsim.bench.runner import TrialResult, make_trials, run_trials
    def gated(trial, want):
        if trial.seed >= 6:  # blocks until the run is stopped
            Path(sys.argv[2], f"blocked-{trial.seed}").touch()
            while True:
                time.sleep(0.02)
        return TrialResult(metrics={"seed": trial.seed})
    if __name__ == "__main__":
        run_trials(make_trials("toy", ["a"], [{"x": 1}], range(200)), gated, out=sys.argv[1],
                   jobs=2, progress=False)
""")


def _sigint_default():
    """SIGINT at its default in the child: a pytest started with SIGINT ignored (a background
    job of a non-interactive shell) would pass SIG_IGN on, and Python would then ignore the
    test's Ctrl-C, so every trial ran (the old flaky failure, "assert 200 < 200")."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_interrupt_keeps_finished_trials(tmp_path):
    """Six trials finish, the rest block until the interrupt: exactly six rows survive."""
    out, marks = tmp_path / "r.jsonl", tmp_path / "marks"
    marks.mkdir()
    script = tmp_path / "gated.py"
    script.write_text(GATED_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(out), str(marks)], start_new_session=True,
                            preexec_fn=_sigint_default, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120  # only so that a broken run fails instead of hanging
        while not (len(read_results(out)) >= 6 and len(list(marks.iterdir())) >= 2):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    finished = read_results(out)
    assert sorted(r["metrics"]["seed"] for r in finished) == list(range(6))
    assert all(r["status"] == "ok" for r in finished)
    raw_lines = out.read_text().splitlines()
    assert len(raw_lines) == len(finished)  # every line written is a whole record
