"""What the viewer does with each message: keep the newest of each kind, draw them together.

The cell publishes at 50 Hz; a browser needs a fraction of that, so ``take`` only
keeps the newest state, receiver frame and plans, and ``draw`` (called at
``viewer.update_hz``) moves the scene once for all of them. Events and counters are
shown as they come. Lenient, as an observer should be: ``take`` returns why it could
not use a message instead of raising.
"""

from __future__ import annotations

from typing import Any

from shared.contract import Event, GripPlan, HandsPlan, Message, ReceiverHands, RobotState, ServiceStats
from shared.mocap.figure import Stance
from shared.viewer.panel import StatusPanel
from shared.viewer.scene import CellView, ObjectShape


class CellPresenter:
    """Routes contract messages to a :class:`CellView` and a :class:`StatusPanel`."""

    def __init__(self, view: CellView, panel: StatusPanel) -> None:
        self.view, self.panel = view, panel
        self._latest: dict[type, Any] = {}
        self.counters: dict[str, dict[str, int]] = {}

    def take(self, message: Message) -> str | None:
        """Keep or show ``message``; the reason it was unusable, else None."""
        match message:
            case Event(kind=kind, detail=detail):
                detail = detail or {}
                self.panel.show_event(kind, detail)
                if kind == "handover_start":
                    if (shape := ObjectShape.from_detail(detail)) is None:
                        return f"handover_start without usable object sizes: {detail}"
                    self.view.show_object_shape(shape)
            case ServiceStats(service=service, counters=counters):
                self.counters[service] = counters
            case _:
                self._latest[type(message)] = message
        return None

    def draw(self) -> None:
        """Move every scene node whose message arrived since the last draw."""
        latest, self._latest = self._latest, {}
        if (state := latest.get(RobotState)) is not None:
            self.view.show_robot(state.q, state.gripper)
            self.view.show_object_pose(state.object.position, state.object.quat_wxyz)
        if (frame := latest.get(ReceiverHands)) is not None:
            self.view.show_receiver(frame.left, frame.right, Stance.reported(frame.height_m, frame.stand))
        if (plan := latest.get(HandsPlan)) is not None:
            self.view.show_plan(plan.left, plan.right)
            self.panel.show_phase(plan.phase, plan.controller)
        if (grip := latest.get(GripPlan)) is not None:
            self.view.show_grip(grip.left, grip.right)

    def show_services(self, alive: set[str]) -> None:
        self.panel.show_services(alive, self.counters)
