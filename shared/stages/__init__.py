"""The per-message logic of the planning, grip and ik services, bus-free.

A service feeds its screened inputs to one of these stages and publishes what
comes back; ``handover check`` feeds a recording's inputs to the same stages,
so the check runs exactly the code the services ran. Each stage module also says
how its stage is built from a configuration tree (``hsmm_stage``, ``grip_stage``,
...). Import the stage modules by name (``shared.stages.grip``): each loads its
own heavy dependencies (CVXPY for grip, PlaCo for ik), which no other service
process may carry.
"""

from shared.stages.base import EVENT_INPUT, HOLD_INPUT, Stage

__all__ = ["EVENT_INPUT", "HOLD_INPUT", "Stage"]
