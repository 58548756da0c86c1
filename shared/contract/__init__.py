"""The v1 message contract: typed messages, keys and the msgpack codec."""

from shared.contract.codec import decode, decode_for_key, encode
from shared.contract.keys import alive_key, check_name, message_type_for_key, topic_key
from shared.contract.messages import (
    GRIPPER_MAX_OPENING_M,
    MESSAGE_TYPES,
    PHASES,
    ROBOT_JOINTS,
    SCHEMA_VERSION,
    Event,
    GripPlan,
    HandPair,
    HandsPlan,
    Message,
    ObjectPose,
    ReceiverHands,
    RobotCommand,
    RobotState,
    ServiceStats,
)

__all__ = [
    "GRIPPER_MAX_OPENING_M",
    "MESSAGE_TYPES",
    "PHASES",
    "ROBOT_JOINTS",
    "SCHEMA_VERSION",
    "Event",
    "GripPlan",
    "HandPair",
    "HandsPlan",
    "Message",
    "ObjectPose",
    "ReceiverHands",
    "RobotCommand",
    "RobotState",
    "ServiceStats",
    "alive_key",
    "check_name",
    "decode",
    "decode_for_key",
    "encode",
    "message_type_for_key",
    "topic_key",
]
