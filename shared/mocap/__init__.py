"""Receiver sources: demonstration replay, a synthetic reactive receiver, live OptiTrack NatNet."""

from shared.mocap.calibration import MotiveToRobot
from shared.mocap.errors import MocapError, NatNetConnectionError, NatNetProtocolError
from shared.mocap.natnet import (
    FrameOfData,
    NatNetVersion,
    RigidBody,
    ServerInfo,
    parse_frame_of_data,
    parse_header,
    parse_server_info,
)
from shared.mocap.natnet_client import NatNetClient, NatNetClientConfig, NatNetCounters, RigidBodyNames
from shared.mocap.natnet_modeldef import ModelDefinitions, RigidBodyDescription, parse_model_def
from shared.mocap.per_handover import ReceiverPerHandover
from shared.mocap.receiver import ReactiveReceiver, ReceiverStatus
from shared.mocap.receiver_params import GraspPoints, ReceiverParams, ReceiverRanges, varied_receiver_params
from shared.mocap.replay import DemonstrationLike, DemonstrationReplay, EndBehaviour, ReplayConfig
from shared.mocap.source import MocapFrame, MocapSource, ObjectObservation, Phase

__all__ = [
    "DemonstrationLike",
    "DemonstrationReplay",
    "EndBehaviour",
    "FrameOfData",
    "GraspPoints",
    "MocapError",
    "MocapFrame",
    "MocapSource",
    "ModelDefinitions",
    "MotiveToRobot",
    "NatNetClient",
    "NatNetClientConfig",
    "NatNetConnectionError",
    "NatNetCounters",
    "NatNetProtocolError",
    "NatNetVersion",
    "ObjectObservation",
    "Phase",
    "ReactiveReceiver",
    "ReceiverParams",
    "ReceiverPerHandover",
    "ReceiverRanges",
    "ReceiverStatus",
    "ReplayConfig",
    "RigidBody",
    "RigidBodyDescription",
    "RigidBodyNames",
    "ServerInfo",
    "parse_frame_of_data",
    "parse_header",
    "parse_model_def",
    "parse_server_info",
    "varied_receiver_params",
]
