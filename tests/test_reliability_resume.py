"""Resume never reports a stale or doubled result; a results file stays valid data."""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import subprocess
import sys

import pytest

from hapticsim.bench.fingerprint import trial_fingerprints
from hapticsim.bench.runner import MAX_TRIALS, TrialResult, make_trials, read_results, run_trials
from hapticsim.errors import ConfigError


def value_trial(trial, want_signals):
    return TrialResult(metrics={"value": float(trial.seed) + trial.case_dict["x"]})


def grid(seeds=3):
    return make_trials("toy", ["a", "b"], [{"x": 1}, {"x": 2}], range(seeds))


class Warnings(list):
    def __call__(self, message: str) -> None:
        self.append(message)


def test_grid_is_deduplicated_in_order():
    trials = make_trials("toy", ["pid", "pid", "fuzzy", "pid"], [{"x": 1}, {"x": 1}, {"x": 2}], [0, 1, 0])
    assert [(t.controller, t.case_dict["x"], t.seed) for t in trials] == [
        (c, x, s) for c in ("pid", "fuzzy") for x in (1, 2) for s in (0, 1)]


def test_runner_runs_a_repeated_trial_once(tmp_path):
    trials = grid(1)
    records = run_trials(trials + trials, value_trial, out=tmp_path / "r.jsonl", jobs=1, progress=False)
    assert len(records) == len(read_results(tmp_path / "r.jsonl")) == len(trials)


def test_huge_grid_is_refused_before_it_is_built():
    with pytest.raises(ConfigError, match="limit"):
        make_trials("toy", ["a"], [{"x": 1}], range(MAX_TRIALS + 1))


def test_resume_without_out_is_an_error():
    with pytest.raises(ConfigError, match="--resume needs --out"):
        run_trials(grid(), value_trial, resume=True, progress=False)


def test_resume_reads_regular_files_only(tmp_path):
    with pytest.raises(ConfigError, match="not a regular file"):
        run_trials(grid(), value_trial, out=tmp_path, resume=True, progress=False)


def test_changed_fingerprint_reruns_only_those_trials_and_says_so(tmp_path):
    out = tmp_path / "r.jsonl"
    fingerprints = {"a": "1", "b": "1"}
    fp = lambda trial: fingerprints[trial.controller]  # noqa: E731
    run_trials(grid(), value_trial, out=out, jobs=1, progress=False, fingerprint=fp)
    fingerprints["b"] = "2"  # e.g. b's parameter file was edited
    warnings = Warnings()
    records = run_trials(grid(), value_trial, out=out, jobs=1, progress=False, resume=True,
                         fingerprint=fp, warn=warnings)
    assert len(records) == 12
    assert sorted({r["controller"] for r in records if r["fingerprint"] == "2"}) == ["b"]
    assert any("6 finished trial(s)" in w and "fingerprint differs" in w for w in warnings)
    on_disk = read_results(out)  # the last row of each key: the new ones for b
    assert len(on_disk) == 12 and all(r["fingerprint"] == fingerprints[r["controller"]] for r in on_disk)


def test_rows_without_a_fingerprint_are_rerun(tmp_path):
    out = tmp_path / "r.jsonl"
    run_trials(grid(), value_trial, out=out, jobs=1, progress=False)  # an old file: no fingerprints
    records = run_trials(grid(), value_trial, out=out, jobs=1, progress=False, resume=True,
                         fingerprint=lambda t: "x", warn=Warnings())
    assert all(r["fingerprint"] == "x" for r in records)


def test_fingerprint_covers_file_contents_and_non_grid_options(tmp_path):
    params = tmp_path / "e.json"
    params.write_text('{"m_k": [0.03, 0.12, 1.0]}')
    trials = make_trials("ar10", [f"fuzzy:{params}", "pid"], [{"object": "sphere", "duration": 1.0}], range(2))
    args = argparse.Namespace(command="bench", system="ar10", controllers=[f"fuzzy:{params}", "pid"],
                              objects=["sphere"], duration=1.0, max_gain=1.0, jobs=2, out="r.jsonl")
    before = trial_fingerprints(args, trials)
    fuzzy, pid = trials[0], trials[2]
    params.write_text('{"m_k": [0.05, 0.2, 1.0]}')
    after = trial_fingerprints(args, trials)
    assert before(fuzzy) != after(fuzzy) and before(pid) == after(pid)
    assert trial_fingerprints(argparse.Namespace(**{**vars(args), "jobs": 1, "out": "o"}), trials)(pid) == after(pid)
    assert trial_fingerprints(argparse.Namespace(**{**vars(args), "max_gain": 2.0}), trials)(pid) != after(pid)
    grown = make_trials("ar10", [f"fuzzy:{params}", "pid", "heuristic"], [{"object": "sphere", "duration": 1.0}],
                        range(2))
    grown_args = argparse.Namespace(**{**vars(args), "controllers": [f"fuzzy:{params}", "pid", "heuristic"]})
    assert trial_fingerprints(grown_args, grown)(pid) == after(pid)  # a grown grid keeps finished cells


def test_second_writer_is_refused_while_the_first_holds_the_lock(tmp_path):
    out = tmp_path / "r.jsonl"
    run_trials(grid(1), value_trial, out=out, jobs=1, progress=False)
    with out.open("rb") as holder:
        fcntl.flock(holder.fileno(), fcntl.LOCK_EX)  # another run writing this file
        with pytest.raises(ConfigError, match="another hapticsim run"):
            run_trials(grid(), value_trial, out=out, resume=True, jobs=1, progress=False)
    assert len(read_results(out)) == 4  # nothing was appended by the refused run
    with pytest.raises(FileExistsError, match="--resume"):
        run_trials(grid(), value_trial, out=out, jobs=1, progress=False)


def test_two_concurrent_runs_never_double_rows(tmp_path):
    """Two processes start on one file at once: one runs, the other is refused."""
    out = tmp_path / "r.jsonl"
    script = ("import sys, time\n"
              "from hapticsim.bench.runner import TrialResult, make_trials, run_trials\n"
              "from hapticsim.cli import guarded\n"
              "def slow(trial, want):\n"
              "    time.sleep(0.05)\n"
              "    return TrialResult(metrics={'s': float(trial.seed)})\n"
              "if __name__ == '__main__':\n"
              "    sys.exit(guarded(lambda: run_trials(make_trials('toy', ['a'], [{'x': 1}], range(20)), slow,\n"
              "             out=sys.argv[1], resume=True, jobs=1, progress=False) and 0))\n")
    path = tmp_path / "w.py"
    path.write_text(script)
    procs = [subprocess.Popen([sys.executable, str(path), str(out)], stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    lines = out.read_text().splitlines()
    assert len(lines) == len({json.loads(line)["key"] for line in lines})  # no key twice
    refused = [err for code, err in results if code == 2]
    assert all("another hapticsim run" in err or "exists" in err for err in refused)
    # Each run either did the whole grid or was refused before writing; none did half.
    assert len(lines) == 20


def test_torn_last_line_is_cut_away_and_foreign_lines_are_warned_with_their_number(tmp_path):
    out = tmp_path / "r.jsonl"
    run_trials(grid(1), value_trial, out=out, jobs=1, progress=False)
    good = out.read_text()
    other = {"key": "finger|x||seed=0", "system": "finger", "status": "ok", "metrics": {"v": 1.0}}
    out.write_text(good + "hello\n" + "5\n" + json.dumps(other) + "\n" + '{"schema": 1, "key": "to')
    warnings = Warnings()
    records = run_trials(grid(2), value_trial, out=out, jobs=1, progress=False, resume=True, warn=warnings)
    assert len(records) == 8 and all(r["system"] == "toy" for r in records)
    text = "\n".join(warnings)
    assert f"{out}:5: skipped, not JSON" in text
    assert f"{out}:6: skipped, a JSON int" in text
    assert f"{out}:8: skipped, a line torn" in text
    assert "1 row(s) of another system or grid (finger)" in text
    lines = out.read_text().splitlines()
    assert not any(line.endswith('"key": "to') for line in lines) and all(lines)  # torn tail cut away
    assert json.loads(lines[6])["system"] == "finger"  # foreign rows are kept in the file
    assert sum(json.loads(line)["system"] == "toy" for line in lines if line.startswith("{")) == 8


def test_read_results_deduplicates_by_key(tmp_path):
    out = tmp_path / "r.jsonl"
    run_trials(grid(1), value_trial, out=out, jobs=1, progress=False)
    out.write_text(out.read_text() * 2)
    assert len(read_results(out)) == 4


@pytest.mark.slow
def test_cli_resume_reruns_trials_whose_param_file_changed(tmp_path):
    """The issue's repro: edit fuzzy:e.json, resume, and the result must be a fresh run's."""
    from hapticsim.controllers.fuzzy import FuzzyParams

    params = tmp_path / "e.json"
    params.write_text(json.dumps(FuzzyParams().to_dict()))
    out = tmp_path / "r.jsonl"
    base = [sys.executable, "-c", "import sys; from hapticsim.cli import main; sys.exit(main())", "bench", "ar10",
            "--controllers", f"fuzzy:{params}", "--objects", "sphere", "--users", "typical", "--seeds", "1",
            "--duration", "1", "--jobs", "1", "--no-progress"]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    subprocess.run(base + ["--out", str(out)], check=True, capture_output=True, env=env)
    edited = {**FuzzyParams().to_dict(), "m_k": [0.05, 0.2, 1.0]}
    params.write_text(json.dumps(edited))
    resumed = subprocess.run(base + ["--out", str(out), "--resume"], capture_output=True, text=True, env=env)
    assert resumed.returncode == 0, resumed.stderr
    assert "fingerprint differs" in resumed.stderr
    fresh_out = tmp_path / "fresh.jsonl"
    subprocess.run(base + ["--out", str(fresh_out)], check=True, capture_output=True, env=env)
    [resumed_row], [fresh_row] = read_results(out), read_results(fresh_out)
    assert resumed_row["metrics"] == fresh_row["metrics"]
