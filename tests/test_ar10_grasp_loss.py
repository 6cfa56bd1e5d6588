"""The frame-based grasp-loss detector against MuJoCo's truth (the object's 2 cm drop).

Held objects: full 30 s rounds of every default controller on every object never
trigger it. Dropped objects (the index and middle fingers driven by F_ref literally, or
the hand opened by overriding sigma_input) trigger it within 0.2 s of the truth's drop.
"""

import pytest

from hapticsim.bench.runner import make_trials
from hapticsim.systems.ar10.bench import DEFAULT_CONTROLLERS, run_ar10_trial
from hapticsim.systems.ar10.plant import AR10_OBJECTS
from hapticsim.systems.ar10.task import Ar10TaskParams, Ar10TripodTask

#: Largest |detection time - truth's 2 cm drop time| allowed [s].
DETECTION_BOUND_S = 0.2


@pytest.mark.parametrize("controller", DEFAULT_CONTROLLERS)
def test_held_objects_never_trigger_it_over_full_rounds(controller):
    cases = [{"object": o, "user": "typical", "finger_reference": "thumb", "targets": (0.8, 1.0, 1.2),
              "duration": 30.0} for o in AR10_OBJECTS]
    for trial in make_trials("ar10", [controller], cases, [0]):
        metrics = run_ar10_trial(trial, want_signals=False).metrics
        assert metrics["truth_max_drop_m"] < 0.02, trial.key  # the truth says: held
        assert metrics["dropped"] == 0.0 and metrics["truth_dropped"] == 0.0, trial.key
        assert metrics["duration_s"] == pytest.approx(30.0 - 0.02), trial.key


def drop_times(object_name, finger_reference="thumb", open_from_step=None):
    """(truth's 2 cm drop time, detector time) [s] of one round that loses the object."""
    params = Ar10TaskParams(round_duration_s=12.0, finger_reference=finger_reference)
    task = Ar10TripodTask(object_name, controller="fuzzy", params=params)
    task.reset(0)
    truth_s = None
    for step in range(params.round_steps):
        sigma = -0.3 if open_from_step is not None and step >= open_from_step else None
        record = task.step(sigma_input=sigma)
        if truth_s is None and task.plant.truth.object_drop_m() > params.drop_threshold_m:
            truth_s = record.frame.time_s
        if task.grasp_lost and truth_s is not None:
            break
    return truth_s, task.grasp_lost_time_s


@pytest.mark.parametrize("object_name", AR10_OBJECTS)
@pytest.mark.parametrize("how", ["literal references", "hand opened"])
def test_a_dropped_object_triggers_it_near_the_truths_drop(object_name, how):
    if how == "literal references":
        truth_s, detected_s = drop_times(object_name, finger_reference="literal")
    else:
        truth_s, detected_s = drop_times(object_name, open_from_step=25)
    assert truth_s is not None, "the object did not drop"
    assert detected_s is not None, "the detector missed the drop"
    assert abs(detected_s - truth_s) <= DETECTION_BOUND_S, (truth_s, detected_s)


def test_bench_reports_the_detected_and_the_truth_drop():
    case = {"object": "sphere", "user": "typical", "finger_reference": "literal", "targets": (0.8, 1.0, 1.2),
            "duration": 10.0}
    metrics = run_ar10_trial(make_trials("ar10", ["fuzzy"], [case], [0])[0], want_signals=False).metrics
    assert metrics["dropped"] == 1.0 and metrics["truth_dropped"] == 1.0
    assert metrics["duration_s"] < 9.0  # the round ended at the detection
