"""The bus: Zenoh sessions, a service's node (publishers, inbox, liveliness, counters)."""

from shared.bus.node import Counters, Node, Publisher, Received
from shared.bus.session import BusConfig, open_client_session, zenoh_config

__all__ = ["BusConfig", "Counters", "Node", "Publisher", "Received", "open_client_session", "zenoh_config"]
