"""Online planners: receiver observations in, the robot's next hand positions out.

One room each: the interface and shared integration (``base``), the bounds and the
rules that build them per handover (``limits``), the learned planner
(``hsmm_planner``) and the baseline (``baseline_planner``). Live code only: training,
evaluation and plots are ``shared.learning``'s and are not imported from here.
"""

from shared.planning.base import IntegratingPlanner, Planner, PlannerInput, PlannerOutput
from shared.planning.baseline_planner import BaselinePlanner
from shared.planning.hsmm_planner import HsmmPlanner
from shared.planning.limits import (
    HandoverLimits,
    PlanLimits,
    PlanningConfig,
    handover_limits,
    plan_limits,
)

__all__ = [
    "BaselinePlanner",
    "HandoverLimits",
    "HsmmPlanner",
    "IntegratingPlanner",
    "PlanLimits",
    "Planner",
    "PlannerInput",
    "PlannerOutput",
    "PlanningConfig",
    "handover_limits",
    "plan_limits",
]
