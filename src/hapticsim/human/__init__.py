"""The simulated person of the AR10 setup: sEMG generator, myocontrol pipeline, operator
model, vibrotactile and on-screen cues (see `SimulatedPerson`)."""

from hapticsim.human.emg import EmgParams, SyntheticEmg
from hapticsim.human.myocontrol import (
    CalibrationPhase,
    MyocontrolCalibration,
    MyocontrolParams,
    MyocontrolPipeline,
    calibrate,
    nmf,
)
from hapticsim.human.operator import (
    USER_PRESETS,
    CalibrationRecording,
    NeuromotorChain,
    Operator,
    OperatorParams,
    calibration_activations,
    user_preset,
)
from hapticsim.human.person import SimulatedPerson
from hapticsim.human.vibrotactile import (
    Cue,
    VibrationMotor,
    VibrotactileParams,
    cue_is_lit,
    screen_cue,
    vibration_intensity,
)

__all__ = [
    "USER_PRESETS",
    "CalibrationPhase",
    "CalibrationRecording",
    "Cue",
    "EmgParams",
    "MyocontrolCalibration",
    "MyocontrolParams",
    "MyocontrolPipeline",
    "NeuromotorChain",
    "Operator",
    "OperatorParams",
    "SimulatedPerson",
    "SyntheticEmg",
    "VibrationMotor",
    "VibrotactileParams",
    "calibrate",
    "calibration_activations",
    "cue_is_lit",
    "nmf",
    "screen_cue",
    "user_preset",
    "vibration_intensity",
]
