"""The v1 message contract: every payload that crosses the bus.

Other tools subscribe to these keys, so the field names below are an external
contract: extend freely with optional fields, bump :data:`SCHEMA_VERSION` to
change or remove one. Positions are metres in the robot world frame (z up,
x from the robot toward the receiver, origin on the floor under the midpoint of
the two arm bases); joint angles are radians; gripper openings are metres.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

from shared.contract.fields import (
    Count,
    Flag,
    Flags,
    Mapping,
    Probabilities,
    Real,
    Scalar,
    StageTimes,
    Text,
    UnitQuaternion,
    Vector,
)
from shared.contract.record import Nested, Optional, Record, spec
from shared.errors import ContractError

SCHEMA_VERSION = 1
ARM_JOINTS = 7
ROBOT_JOINTS = 2 * ARM_JOINTS
PHASES = ("reach", "transfer", "retreat")
CONTROLLERS = ("hsmm", "baseline")  # the planners a handover_start may name, and HandsPlan.controller
GRIPPER_MAX_OPENING_M = 0.08

_POSITION = Vector(3, Real(-100.0, 100.0))
_JOINTS = Vector(ROBOT_JOINTS, Real(-10.0, 10.0))
_GRIPPER = Vector(2, Real(0.0, GRIPPER_MAX_OPENING_M))
_STAMP = Real(0.0, 1e12)
_INPUTS_DOC = ("`seq` of each input this was computed from, by topic (a role after ':', e.g. "
               "'robot/state:hold'); lets `handover check` rebuild the stage exactly")


@dataclass(frozen=True, kw_only=True)
class Message(Record):
    """Common fields of every message.

    ``origin`` is the ``stamp`` of the mocap frame this message descends from,
    carried through every stage so end-to-end latency can be measured anywhere;
    the optional ``trace`` says where along the way the time went.
    """

    #: Key below ``handover/<cell>/`` (a trailing ``/*`` takes a suffix, e.g. the service name).
    TOPIC: ClassVar[str]

    v: int = spec(Count(), doc="schema version", default=SCHEMA_VERSION)
    seq: int = spec(Count(), doc="per-publisher sequence number", default=0)
    stamp: float = spec(_STAMP, doc="sender wall clock [s]", default=0.0)
    origin: float = spec(_STAMP, doc="stamp of the originating mocap frame [s]", default=0.0)
    trace: tuple[tuple[str, float, float], ...] | None = spec(
        Optional(StageTimes()),
        doc="latency trace: each stage that forwards the message appends its name and its receive and "
            "publish wall clocks [s] (stage time needs no clock agreement)",
        default=None,
    )

    def __post_init__(self) -> None:
        check_version(self.v)
        super().__post_init__()

    @classmethod
    def required_on_wire(cls, field: dataclasses.Field) -> bool:
        """The version too: the constructor defaults ``v``, but bytes without one are refused."""
        return field.name == "v" or super().required_on_wire(field)


def check_version(version: object) -> None:
    """Refuse any schema version but the one this build speaks."""
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise ContractError(
            f"unsupported schema version {version!r}; this build speaks v{SCHEMA_VERSION}"
        )


@dataclass(frozen=True, kw_only=True)
class HandPair(Record):
    """Left and right hand positions [m]."""

    left: tuple[float, ...] = spec(_POSITION, doc="left hand [m]")
    right: tuple[float, ...] = spec(_POSITION, doc="right hand [m]")


@dataclass(frozen=True, kw_only=True)
class ObjectPose(Record):
    """Pose of the handed-over object."""

    position: tuple[float, ...] = spec(_POSITION, doc="object centre [m]")
    quat_wxyz: tuple[float, ...] = spec(UnitQuaternion(), doc="orientation, w first")


@dataclass(frozen=True, kw_only=True)
class ReceiverHands(Message):
    """The receiver's tracked hands (and the object, when tracked)."""

    TOPIC: ClassVar[str] = "mocap/receiver"

    left: tuple[float, ...] = spec(_POSITION, doc="receiver left hand [m]")
    right: tuple[float, ...] = spec(_POSITION, doc="receiver right hand [m]")
    object: tuple[float, ...] | None = spec(
        Optional(_POSITION), doc="tracked object centre [m]", default=None
    )
    phase: str | None = spec(
        Optional(Text()), doc="receiver's own phase label, when the source knows it", default=None
    )
    height_m: float | None = spec(
        Optional(Real(0.5, 2.5)), doc="receiver's stature, when the source knows it [m]", default=None
    )
    stand: tuple[float, ...] | None = spec(
        Optional(Vector(2, Real(-100.0, 100.0))),
        doc="floor point (x, y) under the receiver's shoulder line, when the source knows it [m]", default=None,
    )

    @property
    def person(self) -> tuple[float | None, tuple[float, ...] | None]:
        """Who is reaching, as far as the source says: (stature, stand). Another value is
        another person (the varied synthetic receivers change at a handover start)."""
        return self.height_m, self.stand


@dataclass(frozen=True, kw_only=True)
class RobotState(Message):
    """Measured state of both arms, grippers and the object."""

    TOPIC: ClassVar[str] = "robot/state"

    q: tuple[float, ...] = spec(_JOINTS, doc="joint angles, left j1..7 then right j1..7 [rad]")
    hands: HandPair = spec(Nested(HandPair), doc="TCP positions {left, right} [m]")
    gripper: tuple[float, ...] = spec(_GRIPPER, doc="gripper openings (left, right) [m]")
    object: ObjectPose = spec(Nested(ObjectPose), doc="object pose {position, quat_wxyz}")
    held_by_robot: tuple[bool, ...] | None = spec(
        Optional(Flags(2)), doc="object attached to (left, right) gripper", default=None
    )
    held_by_receiver: tuple[bool, ...] | None = spec(
        Optional(Flags(2)), doc="object attached to receiver (left, right) hand", default=None
    )
    dropped: bool | None = spec(Optional(Flag()), doc="object fell", default=None)
    sim_time_s: float | None = spec(
        Optional(_STAMP), doc="simulated time since the simulator started [s]; None from real arms", default=None
    )

    @property
    def clock_s(self) -> float:
        """When this state holds on the robot's own clock: the simulated time in a simulated
        cell (which may run slower than the wall clock), the wall-clock stamp on real arms.
        Whatever reacts to the robot's motion in time (the gripper's confirmation, the
        synthetic receiver) reads this, so a simulator behind real time slows it alike."""
        return self.stamp if self.sim_time_s is None else self.sim_time_s


@dataclass(frozen=True, kw_only=True)
class HandsPlan(Message):
    """Predicted next robot hand positions and the handover phase belief."""

    TOPIC: ClassVar[str] = "plan/hands"

    left: tuple[float, ...] = spec(_POSITION, doc="predicted left hand [m]")
    right: tuple[float, ...] = spec(_POSITION, doc="predicted right hand [m]")
    phase: tuple[float, ...] = spec(
        Probabilities(len(PHASES)), doc="probabilities of (reach, transfer, retreat)"
    )
    controller: str | None = spec(Optional(Text()), doc="'hsmm' or 'baseline'", default=None)
    inputs: dict | None = spec(Optional(Mapping(Count())), doc=_INPUTS_DOC, default=None)


@dataclass(frozen=True, kw_only=True)
class GripPlan(Message):
    """Hand targets that keep the grip width constant."""

    TOPIC: ClassVar[str] = "plan/grip"

    left: tuple[float, ...] = spec(_POSITION, doc="constrained left hand [m]")
    right: tuple[float, ...] = spec(_POSITION, doc="constrained right hand [m]")
    grip: tuple[float, ...] = spec(Vector(3), doc="grip vector left - right [m]")
    status: str = spec(Text(), doc="solver status: closed_form, qp, held_*")
    phase: tuple[float, ...] | None = spec(
        Optional(Probabilities(len(PHASES))), doc="phase belief passed through", default=None
    )
    width_error_m: float | None = spec(
        Optional(Real()), doc="deviation of the hand distance from the initial grip width [m]", default=None
    )
    inputs: dict | None = spec(Optional(Mapping(Count())), doc=_INPUTS_DOC, default=None)


@dataclass(frozen=True, kw_only=True)
class RobotCommand(Message):
    """Joint position command for both arms and the grippers."""

    TOPIC: ClassVar[str] = "robot/command"

    q: tuple[float, ...] = spec(_JOINTS, doc="joint targets, left j1..7 then right j1..7 [rad]")
    gripper: tuple[float, ...] = spec(_GRIPPER, doc="gripper opening targets (left, right) [m]")
    reached: tuple[bool, ...] | None = spec(
        Optional(Flags(2)), doc="IK reached the (left, right) target within tolerance", default=None
    )
    limited: bool | None = spec(
        Optional(Flag()), doc="a joint or velocity limit clipped the solution", default=None
    )
    inputs: dict | None = spec(Optional(Mapping(Count())), doc=_INPUTS_DOC, default=None)


@dataclass(frozen=True, kw_only=True)
class Event(Message):
    """Phase changes, handover start/end, faults (key ``event/<kind>``)."""

    TOPIC: ClassVar[str] = "event/*"

    kind: str = spec(Text(), doc="event kind, equals the key suffix")
    detail: dict | None = spec(
        Optional(Mapping(Scalar())), doc="free-form details", default=None
    )


@dataclass(frozen=True, kw_only=True)
class HandoverStartDetail(Record):
    """The object the simulator has just put in the robot's grippers."""

    index: int = spec(Count(), doc="handover number, from 0")
    object: str = spec(Text(), doc="catalogue name of the object")
    grip_width_m: float = spec(Real(0.0, 10.0), doc="distance between the robot's hands holding it [m]")
    shape: str = spec(Text(), doc="'box', 'cylinder' or 'sphere'")
    depth_m: float = spec(Real(0.0, 10.0), doc="extent along x, toward the receiver [m]")
    width_m: float = spec(Real(0.0, 10.0), doc="extent along y, between the robot's hands [m]")
    height_m: float = spec(Real(0.0, 10.0), doc="extent along z [m]")
    controller: str | None = spec(
        Optional(Text()), doc="the one planner that publishes for this handover ('hsmm' or 'baseline'); "
        "absent: every running planner", default=None)
    trial: str | None = spec(Optional(Text()), doc="the study trial this handover runs, when one was requested",
                             default=None)


@dataclass(frozen=True, kw_only=True)
class TrialRequestDetail(Record):
    """The handover a study asks the cell to run next (docs/study.md)."""

    trial: str = spec(Text(), doc="trial id, e.g. 'P01-3'")
    object: str = spec(Text(), doc="catalogue name of the object to hand over")
    controller: str = spec(Text(), doc="the planner to steer it: 'hsmm' or 'baseline'")


@dataclass(frozen=True, kw_only=True)
class HandoverEndDetail(Record):
    """How one handover ended, as the simulator judged it."""

    index: int = spec(Count(), doc="handover number, from 0")
    object: str = spec(Text(), doc="catalogue name of the object")
    outcome: str = spec(Text(), doc="'succeeded', 'dropped' or 'timed_out'")
    succeeded: bool = spec(Flag(), doc="outcome is succeeded")
    dropped: bool = spec(Flag(), doc="outcome is dropped")
    duration_s: float = spec(Real(0.0), doc="from start to end [s]")
    robot_hold_width_error_max_m: float = spec(
        Real(0.0), doc="largest grip width error while the robot alone held the object [m]")
    robot_hold_width_error_mean_m: float = spec(Real(0.0), doc="mean of that error [m]")
    receiver_contact_width_error_max_m: float | None = spec(
        Optional(Real(0.0)), doc="largest grip width error while a receiver palm touched the object before "
        "the receiver held it [m] (the person's push shares in it)", default=None)
    hand_speed_max_mps: float = spec(Real(0.0), doc="robot hands' peak speed while holding [m/s]")
    released_at_s: float | None = spec(
        Optional(Real(0.0)), doc="when the robot let go, from the start [s]", default=None)


@dataclass(frozen=True, kw_only=True)
class TypedEvent(Event):
    """An ``Event`` of one kind on its own key (``TOPIC`` ``event/<kind>``) with a typed ``detail``.

    On the wire it is the same map as any event, so readers of ``event/*`` keep working.
    """

    def __post_init__(self) -> None:
        super().__post_init__()
        kind = self.TOPIC.rsplit("/", 1)[1]
        if self.kind != kind:
            raise ContractError(f"{type(self).__name__}: kind must be {kind!r}, got {self.kind!r}")


@dataclass(frozen=True, kw_only=True)
class HandoverStart(TypedEvent):
    """``event/handover_start``: the object the new handover is about."""

    TOPIC: ClassVar[str] = "event/handover_start"

    kind: str = spec(Text(), doc="always 'handover_start'", default="handover_start")
    detail: HandoverStartDetail = spec(Nested(HandoverStartDetail), doc="the object handed over")


@dataclass(frozen=True, kw_only=True)
class HandoverEnd(TypedEvent):
    """``event/handover_end``: how the handover ended."""

    TOPIC: ClassVar[str] = "event/handover_end"

    kind: str = spec(Text(), doc="always 'handover_end'", default="handover_end")
    detail: HandoverEndDetail = spec(Nested(HandoverEndDetail), doc="the outcome and its measures")


@dataclass(frozen=True, kw_only=True)
class FrankaStreamDetail(Record):
    """One arm's command stream went silent (the driver stopped the arm) or came back."""

    arm: str = spec(Text(), doc="'left' or 'right'")
    state: str = spec(Text(), doc="'stopped' (watchdog: brought to rest and held) or 'resumed'")
    watchdog_stops: int = spec(Count(), doc="watchdog stops of this arm so far")


@dataclass(frozen=True, kw_only=True)
class FrankaStream(TypedEvent):
    """``event/franka_stream``: the franka driver's watchdog stopped an arm, or it follows again."""

    TOPIC: ClassVar[str] = "event/franka_stream"

    kind: str = spec(Text(), doc="always 'franka_stream'", default="franka_stream")
    detail: FrankaStreamDetail = spec(Nested(FrankaStreamDetail), doc="which arm, stopped or resumed")


@dataclass(frozen=True, kw_only=True)
class FrankaConnectionDetail(Record):
    """An arm's (or its hand's) franky connection was made or lost."""

    arm: str = spec(Text(), doc="'left' or 'right'")
    host: str = spec(Text(), doc="the arm's FCI address")
    connected: bool = spec(Flag(), doc="true: (re)connected; false: lost, retrying with back-off")
    hand: bool = spec(Flag(), doc="the gripper's connection, not the arm's", default=False)
    attempts: int | None = spec(Optional(Count()), doc="failed attempts before this connection", default=None)
    error: str | None = spec(Optional(Text()), doc="why it was lost (exception type)", default=None)


@dataclass(frozen=True, kw_only=True)
class FrankaConnection(TypedEvent):
    """``event/franka_connection``: an arm or hand connected, or its connection was lost."""

    TOPIC: ClassVar[str] = "event/franka_connection"

    kind: str = spec(Text(), doc="always 'franka_connection'", default="franka_connection")
    detail: FrankaConnectionDetail = spec(Nested(FrankaConnectionDetail), doc="which arm, and what happened")


@dataclass(frozen=True, kw_only=True)
class FrankaFaultDetail(Record):
    """Why the driver refuses to drive an arm."""

    arm: str = spec(Text(), doc="'left' or 'right'")
    error: str = spec(Text(), doc="e.g. the robot is not the configured robot.model")


@dataclass(frozen=True, kw_only=True)
class FrankaFault(TypedEvent):
    """``event/franka_fault``: the franka driver will not drive this arm and exits."""

    TOPIC: ClassVar[str] = "event/franka_fault"

    kind: str = spec(Text(), doc="always 'franka_fault'", default="franka_fault")
    detail: FrankaFaultDetail = spec(Nested(FrankaFaultDetail), doc="the arm and the reason")


@dataclass(frozen=True, kw_only=True)
class TrialRequest(TypedEvent):
    """``event/trial_request``: a study asks for its next trial (``handover study run``)."""

    TOPIC: ClassVar[str] = "event/trial_request"

    kind: str = spec(Text(), doc="always 'trial_request'", default="trial_request")
    detail: TrialRequestDetail = spec(Nested(TrialRequestDetail), doc="the trial, its object and controller")


@dataclass(frozen=True, kw_only=True)
class ServiceStats(Message):
    """Per-service counters, published once a second (key ``stats/<service>``)."""

    TOPIC: ClassVar[str] = "stats/*"

    service: str = spec(Text(), doc="service name")
    counters: dict = spec(Mapping(Count()), doc="received, published, dropped_invalid, ...")


MESSAGE_TYPES: tuple[type[Message], ...] = (
    ReceiverHands,
    RobotState,
    HandsPlan,
    GripPlan,
    RobotCommand,
    Event,
    HandoverStart,
    HandoverEnd,
    FrankaStream,
    FrankaConnection,
    FrankaFault,
    TrialRequest,
    ServiceStats,
)
