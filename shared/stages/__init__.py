"""The per-message logic of the planning, grip and ik services, bus-free.

A service feeds its screened inputs to one of these stages and publishes what
comes back; ``handover check`` feeds a recording's inputs to the same stages,
so the check runs exactly the code the services ran.
"""

from shared.stages.base import EVENT_INPUT, HOLD_INPUT, Stage
from shared.stages.grip import GripStage
from shared.stages.ik import IkStage
from shared.stages.planning import PlanningStage

__all__ = ["EVENT_INPUT", "HOLD_INPUT", "GripStage", "IkStage", "PlanningStage", "Stage"]
