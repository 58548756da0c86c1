"""The bus: Zenoh sessions, a service's node (publishers, inbox, liveliness, counters)."""

from shared.bus.node import Counters, Node, Publisher, Received
from shared.bus.session import BusConfig, KeyPublishers, open_client_session, zenoh_config

__all__ = [
    "BusConfig", "Counters", "KeyPublishers", "Node", "Publisher", "Received", "open_client_session",
    "zenoh_config",
]
