"""Every loader names the file, the field and what was expected (examples from the issue).

The property-based tests of the same loaders are in test_reliability_properties.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hapticsim.controllers import make_force_controller
from hapticsim.controllers.fuzzy import FuzzyParams
from hapticsim.controllers.nn import NnModel
from hapticsim.systems.ar10.tuning import TuneGlispConfig, load_session, start_session
from hapticsim.validation import LoadError

DEFAULT_MODEL = Path(__file__).resolve().parents[1] / "src" / "hapticsim" / "data" / "nn_default.npz"


def write(folder: Path, name: str, text: str | bytes) -> Path:
    path = folder / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
    return path


# ----- examples: the messages the issue names ----------------------------------------------------------
@pytest.mark.parametrize("spec, content, expected", [
    ("fuzzy", '{"m_ef": "abc"}', "field 'm_ef': expected a list of numbers, got 'abc'"),
    ("fuzzy", '{"rules": 5}', "field 'rules': expected a list of lists of strings, got 5"),
    ("fuzzy", "5", "expected a JSON object, got 5"),
    ("heuristic", '{"k_bar": true}', "field 'k_bar': expected a finite number"),
    ("heuristic", '{"k_bar": 1e308}', "field 'k_bar': expected a finite number in [-1e+06, 1e+06]"),
    ("heuristic", '{"k_bar": NaN}', "NaN is not a number JSON allows"),
    ("fuzzy", '{"m_ef": [1, 2', "invalid JSON at line 1"),
    ("fuzzy", '{"nope": 1}', "only the fields m_ef, m_df, m_k, rules"),
])
def test_parameter_file_errors_name_file_field_and_expectation(tmp_path, spec, content, expected):
    path = write(tmp_path, "e.json", content)
    with pytest.raises(LoadError) as err:
        make_force_controller(f"{spec}:{path}", 0.02)
    assert str(path) in str(err.value) and expected in str(err.value)


def test_empty_spec_path_is_refused_not_the_defaults():
    with pytest.raises(LoadError, match="empty path"):
        make_force_controller("fuzzy:", 0.02)


def test_a_valid_parameter_file_still_loads(tmp_path):
    path = write(tmp_path, "e.json", json.dumps(FuzzyParams().to_dict()))
    assert make_force_controller(f"fuzzy:{path}", 0.02) is not None


def test_nn_weights_finite_but_absurd_are_refused(tmp_path):
    with np.load(DEFAULT_MODEL, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["W1"] = np.full_like(arrays["W1"], 1e308)
    path = tmp_path / "m.npz"
    np.savez(path, **arrays)
    with pytest.raises(LoadError, match="W1 has entries beyond"):
        NnModel.load(path)


def _session(tmp_path: Path) -> tuple[Path, dict]:
    session = start_session(TuneGlispConfig(queries=3))
    path = tmp_path / "s.json"
    session.save(path)
    return path, json.loads(path.read_text())


@pytest.mark.parametrize("mutate, expected", [
    (lambda d: d.__setitem__("history", 5), "field 'history': expected a list of JSON objects, got 5"),
    (lambda d: d.__setitem__("source", [1, 2]), "field 'source': expected a JSON object, got [1, 2]"),
    (lambda d: d["optimizer"]["samples"][0].__setitem__(0, float("nan")), "NaN is not a number JSON allows"),
    (lambda d: d["optimizer"]["samples"][0].__setitem__(0, "x"), "field 'optimizer.samples[0]'"),
    (lambda d: d["config"].__setitem__("queries", "3"), "field 'config.queries': expected an integer"),
])
def test_session_errors_name_the_field(tmp_path, mutate, expected):
    path, data = _session(tmp_path)
    mutate(data)
    path.write_text(json.dumps(data))
    with pytest.raises(LoadError) as err:
        load_session(path)
    assert expected in str(err.value) and str(path) in str(err.value)


def test_session_roundtrip_still_loads(tmp_path):
    path, _ = _session(tmp_path)
    assert load_session(path).config.queries == 3
