"""Learning from demonstration: the model and what runs it online (features, HSMM, GMR).

This facade is what the live hsmm service loads, so it names only the inference
parts. The offline tools are imported from their modules and are never loaded by
the live path: ``shared.learning.fitting`` (EM), ``shared.learning.training``
(``train``), ``shared.learning.evaluation`` (``evaluate``, with matplotlib plots from
``shared.learning.plots``). The planners that drive the model are ``shared.planning``.
"""

from shared.learning.baseline import StraightLineController
from shared.learning.features import FeatureLayout, Normaliser, OnlineFeatures, input_features, output_features
from shared.learning.forward import OnlineForward, backward, forward
from shared.learning.gmr import GmrRegressor
from shared.learning.hsmm import DurationTable, HsmmParams
from shared.learning.model import TrainedModel, load_model, save_model

__all__ = [
    "DurationTable", "FeatureLayout", "GmrRegressor", "HsmmParams", "Normaliser", "OnlineFeatures", "OnlineForward",
    "StraightLineController", "TrainedModel", "backward", "forward", "input_features", "load_model",
    "output_features", "save_model",
]
