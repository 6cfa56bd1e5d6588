"""Grasp prediction for exoskeleton-glove control (the grasp-prediction paper, Chauhan et al. 2019).

Data: the 33 Feix grasps and their postures (`grasps`), a **synthetic** HUST-like trajectory
generator and a loader for real recordings (`dataset`). Prediction core, pure numpy: PCA
(Eq. 1-4, `pca`), regression-based prediction (Eq. 5-9, `regression`), trajectory-based
prediction with Gaussian processes (Eq. 10-19 and Algorithm 1, `trajectory`) and the
evaluation of Sec. III-A (Eq. 20, Table I, Fig. 6, `evaluate`). The glove experiment of
Sec. III-B (recordings made in the MuJoCo glove model, Fig. 11) is
`hapticsim.systems.glove.experiment`; it needs MuJoCo, so it is not imported here.
"""

from hapticsim.prediction.dataset import (
    FILE_COLUMNS,
    SyntheticDatasetParams,
    Trial,
    TrajectoryDataset,
    generate_dataset,
    load_trajectories,
    save_trajectories,
)
from hapticsim.prediction.evaluate import (
    PAPER_TABLE_I,
    EvaluationParams,
    EvaluationResult,
    evaluate_dataset,
    run_evaluation,
)
from hapticsim.prediction.grasps import (
    GRASPS,
    GROUPS,
    JOINT_NAMES_12,
    JOINT_NAMES_16,
    Grasp,
    HandCoupling,
    final_postures_deg,
    grasp,
    grasp_group,
    same_group,
)
from hapticsim.prediction.pca import PcaModel, fit_pca
from hapticsim.prediction.regression import (
    RegressionModel,
    RegressionParams,
    RegressionPrediction,
    RegressionPredictor,
)
from hapticsim.prediction.trajectory import (
    GpParams,
    GpTable,
    TrajectoryParams,
    TrajectoryPrediction,
    TrajectoryPredictor,
    fit_gp_table,
    gp_posterior,
    resample_normalized,
)

__all__ = [
    "FILE_COLUMNS",
    "GRASPS",
    "GROUPS",
    "JOINT_NAMES_12",
    "JOINT_NAMES_16",
    "PAPER_TABLE_I",
    "EvaluationParams",
    "EvaluationResult",
    "GpParams",
    "GpTable",
    "Grasp",
    "HandCoupling",
    "PcaModel",
    "RegressionModel",
    "RegressionParams",
    "RegressionPrediction",
    "RegressionPredictor",
    "SyntheticDatasetParams",
    "TrajectoryDataset",
    "TrajectoryParams",
    "TrajectoryPrediction",
    "TrajectoryPredictor",
    "Trial",
    "evaluate_dataset",
    "final_postures_deg",
    "fit_gp_table",
    "fit_pca",
    "generate_dataset",
    "gp_posterior",
    "grasp",
    "grasp_group",
    "load_trajectories",
    "resample_normalized",
    "run_evaluation",
    "same_group",
    "save_trajectories",
]
