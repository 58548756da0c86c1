"""Learning from demonstration: features, HSMM, GMR, planners, training and evaluation."""

from shared.learning.baseline import StraightLineController
from shared.learning.evaluation import evaluate, evaluate_model, rollout
from shared.learning.features import FeatureLayout, Normaliser, OnlineFeatures, input_features, output_features
from shared.learning.fitting import FitOptions, fit_em, fit_supervised
from shared.learning.forward import OnlineForward, backward, forward
from shared.learning.gmr import GmrRegressor
from shared.learning.hsmm import DurationTable, HsmmParams
from shared.learning.model import TrainedModel, load_model, save_model
from shared.learning.planner import BaselinePlanner, HsmmPlanner, PlanLimits, Planner, PlannerInput, PlannerOutput
from shared.learning.training import TrainConfig, TrainReport, fit_model, train

__all__ = [
    "BaselinePlanner", "DurationTable", "FeatureLayout", "FitOptions", "GmrRegressor", "HsmmParams", "HsmmPlanner",
    "Normaliser", "OnlineFeatures", "OnlineForward", "PlanLimits", "Planner", "PlannerInput", "PlannerOutput",
    "StraightLineController", "TrainConfig", "TrainReport", "TrainedModel", "backward", "evaluate", "evaluate_model",
    "fit_em", "fit_model", "fit_supervised", "forward", "input_features", "load_model", "output_features", "rollout",
    "save_model", "train",
]
