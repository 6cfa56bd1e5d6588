"""Property-based tests (hypothesis): malformed JSON, npz and JSONL for every loader.

Each generated file must load, or end in our error type (ConfigError, of which LoadError
is one: a single ``hapticsim: error:`` line), never in another exception.
"""

from __future__ import annotations

import io
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from hapticsim.bench.runner import TrialResult, make_trials, run_trials, scan_results
from hapticsim.controllers import make_force_controller
from hapticsim.controllers.nn import NnModel
from hapticsim.errors import ConfigError
from hapticsim.systems.ar10.tuning import TuneGlispConfig, load_session, start_session

hypothesis = pytest.importorskip("hypothesis")  # in the test extra (constraints.txt pins it)
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

# derandomize: the same examples on every run, so CI cannot pass once and fail the next time;
# run with more examples by hand when a loader changes.
SETTINGS = settings(max_examples=60, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
DEFAULT_MODEL = Path(__file__).resolve().parents[1] / "src" / "hapticsim" / "data" / "nn_default.npz"


def write(folder: Path, name: str, content: bytes) -> Path:
    path = folder / name
    path.write_bytes(content)
    return path


def _session(folder: Path) -> tuple[Path, dict]:
    session = start_session(TuneGlispConfig(queries=3))
    path = folder / "s.json"
    session.save(path)
    return path, json.loads(path.read_text())


# ----- properties --------------------------------------------------------------------------------------
json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=6), children, max_size=5),
    max_leaves=20)
fuzzy_like = st.fixed_dictionaries({}, optional={
    "m_ef": json_values | st.lists(st.floats(), min_size=5, max_size=5),
    "m_df": json_values | st.lists(st.floats(allow_nan=False), min_size=3, max_size=3),
    "m_k": json_values | st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    "rules": json_values | st.lists(st.lists(st.sampled_from(["very_low", "medium", "x", 3]), min_size=3,
                                             max_size=3), min_size=5, max_size=5)})
heuristic_like = st.fixed_dictionaries({}, optional={"k_bar": json_values, "gamma": json_values,
                                                     "f_bar_n": json_values})


def _loads_or_our_error(call):
    """(loaded object, None) or (None, our error); any other exception fails the test.

    LoadError is a ConfigError: the CLI prints it as one "hapticsim: error:" line.
    """
    try:
        return call(), None
    except ConfigError as exc:
        return None, exc


@SETTINGS
@given(content=st.one_of(
    st.binary(max_size=60),
    st.text(max_size=60),
    json_values.map(json.dumps),
    fuzzy_like.map(json.dumps),
    heuristic_like.map(json.dumps),
))
def test_any_parameter_file_loads_or_is_our_error(tmp_path, content):
    path = write(tmp_path, "p.json", content if isinstance(content, bytes) else content.encode("utf-8", "replace"))
    for spec in ("fuzzy", "heuristic"):
        controller, error = _loads_or_our_error(lambda: make_force_controller(f"{spec}:{path}", 0.02))
        if error is not None:
            assert path.name in str(error), error  # the message names the file
        else:  # what loads must work: finite gains for a plausible reading
            gains = np.asarray(controller(np.full(3, 1.0), np.array([0.9, 0.5, 0.5])), dtype=float)
            assert gains.shape == (3,) and np.all(np.isfinite(gains)), gains


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


array_values = st.one_of(
    st.integers(0, 4).flatmap(lambda n: st.lists(st.floats(width=64), min_size=n, max_size=n).map(np.array)),
    st.floats().map(np.float64).map(np.array),
    st.text(max_size=20).map(np.array),
    st.just(np.zeros((2, 2, 2))),
    st.just(np.array([True, False])),
)


@SETTINGS
@given(data=st.data())
def test_any_model_file_loads_or_is_our_error(tmp_path, data):
    with np.load(DEFAULT_MODEL, allow_pickle=False) as model:
        arrays = {k: model[k] for k in model.files}
    kind = data.draw(st.sampled_from(["replace", "drop", "bytes", "truncate"]))
    if kind == "replace":
        for name in data.draw(st.lists(st.sampled_from(sorted(arrays)), min_size=1, max_size=3)):
            arrays[name] = data.draw(array_values)
        content = _npz_bytes(arrays)
    elif kind == "drop":
        for name in data.draw(st.lists(st.sampled_from(sorted(arrays)), min_size=1, max_size=3)):
            arrays.pop(name, None)
        content = _npz_bytes(arrays)
    elif kind == "bytes":
        content = data.draw(st.binary(max_size=200))
    else:
        full = _npz_bytes(arrays)
        content = full[: data.draw(st.integers(0, len(full) - 1))]
    path = write(tmp_path, "m.npz", content)
    model, error = _loads_or_our_error(lambda: NnModel.load(path))
    if error is not None:
        assert path.name in str(error), error
    else:  # only a file whose weights are all finite and bounded loads
        weights = (model.W1, model.b1, model.W2, model.b2, model.W_out, model.b_out)
        assert all(np.all(np.isfinite(w)) and np.all(np.abs(w) <= 1e6) for w in weights), path


def _mutations(valid: dict):
    """Strategies that replace one field anywhere in a valid session by any JSON value."""
    def paths(value, prefix=()):
        yield prefix
        if isinstance(value, dict):
            for k, v in value.items():
                yield from paths(v, prefix + (k,))
        elif isinstance(value, list):
            for i, v in enumerate(value[:3]):
                yield from paths(v, prefix + (i,))
    return sorted(set(paths(valid)) - {()}, key=repr)


@SETTINGS
@given(data=st.data())
def test_any_session_file_loads_or_is_our_error(tmp_path, data):
    with tempfile.TemporaryDirectory() as folder:
        path, valid = _session(Path(folder))
    paths = _mutations(valid)
    session = json.loads(json.dumps(valid))
    for _ in range(data.draw(st.integers(1, 3))):
        where = data.draw(st.sampled_from(paths))
        target = session
        try:
            for key in where[:-1]:
                target = target[key]
            target[where[-1]] = data.draw(json_values)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation changed the shape above this path
    path = write(tmp_path, "s.json", json.dumps(session).encode())
    loaded, error = _loads_or_our_error(lambda: load_session(path))
    if error is not None:
        assert path.name in str(error), error
    else:  # a session that loads holds a finite history of answered queries
        assert isinstance(loaded.history, list), type(loaded.history)


def _toy(trial, want_signals):
    return TrialResult(metrics={"v": float(trial.seed)})


@SETTINGS
@given(lines=st.lists(st.one_of(json_values.map(json.dumps), st.text(max_size=30),
                                st.builds(lambda k: json.dumps({"key": k, "status": "ok", "metrics": {}}),
                                          st.sampled_from(["toy|a|x=1|seed=0", "other"]))), max_size=8),
       tail=st.binary(max_size=20))
def test_any_results_file_resumes_or_is_our_error(tmp_path, lines, tail):
    content = ("\n".join(lines) + "\n").encode("utf-8", "surrogatepass") + tail
    scanned = scan_results(content)  # never raises
    assert all(isinstance(r, dict) and isinstance(r["key"], str) for r in scanned.records)
    out = tmp_path / f"r{abs(hash(content))}.jsonl"
    out.write_bytes(content)
    trials = make_trials("toy", ["a"], [{"x": 1}], range(2))
    try:
        records = run_trials(trials, _toy, out=out, jobs=1, resume=True, progress=False, warn=lambda m: None)
    except ConfigError:
        return
    assert {r["key"] for r in records} == {t.key for t in trials}
    assert all(math.isfinite(r["metrics"].get("v", 0.0)) for r in records if r["status"] == "ok")
