"""MuJoCo simulation of the bimanual handover cell (pure library, no bus).

``Simulator`` is the step object; ``render`` (import it explicitly) needs an OpenGL
backend and is kept out of this namespace so the physics never depends on one.
"""

from shared.sim.config import MAX_TIMESTEP_S, SimConfig
from shared.objects import (
    DATASET_OBJECTS,
    STUDY_OBJECTS,
    GraspStyle,
    HandoverObject,
    Shape,
    get_object,
    object_names,
)
from shared.sim.scene import CAMERAS, Scene, SceneIndex, build_scene, build_spec
from shared.sim.simulator import DEFAULT_OBJECT, Simulator
from shared.sim.state import SimState

__all__ = [
    "CAMERAS",
    "DATASET_OBJECTS",
    "DEFAULT_OBJECT",
    "MAX_TIMESTEP_S",
    "STUDY_OBJECTS",
    "GraspStyle",
    "HandoverObject",
    "Scene",
    "SceneIndex",
    "Shape",
    "SimConfig",
    "SimState",
    "Simulator",
    "build_scene",
    "build_spec",
    "get_object",
    "object_names",
]
