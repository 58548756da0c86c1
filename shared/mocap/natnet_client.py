"""Live OptiTrack client: NatNet over UDP, unicast or multicast, as a MocapSource.

Handshake on the command socket (server port 1510): NAT_CONNECT is answered by
NAT_SERVERINFO, whose NatNet version selects the frame parser; then
NAT_REQUEST_MODELDEF is answered by NAT_MODELDEF, which maps the configured
rigid body names to streamed ids. Frames arrive on the data socket (port 1511,
multicast group 239.255.42.99 by default); in unicast some Motive versions send
them to the command socket instead, so both are polled. Unicast clients send
NAT_KEEPALIVE so Motive keeps streaming.

``next_frame`` never blocks: it drains what has arrived, keeps the newest frame
and converts it to the robot world frame. Bad packets are counted and dropped.
"""

from __future__ import annotations

import logging
import select
import socket
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from shared.errors import ConfigError
from shared.mocap.calibration import MotiveToRobot
from shared.mocap.errors import NatNetConnectionError, NatNetProtocolError
from shared.mocap.natnet import (
    DEFAULT_COMMAND_PORT,
    DEFAULT_DATA_PORT,
    DEFAULT_MULTICAST_GROUP,
    NAT_FRAMEOFDATA,
    NAT_MODELDEF,
    NAT_SERVERINFO,
    FrameOfData,
    NatNetVersion,
    RigidBody,
    ServerInfo,
    parse_frame_of_data,
    parse_header,
    parse_server_info,
)
from shared.mocap.natnet_builder import build_connect, build_keepalive, build_request_modeldef
from shared.mocap.natnet_modeldef import ModelDefinitions, parse_model_def
from shared.mocap.source import MocapFrame, MocapSource, ObjectObservation

LOG = logging.getLogger(__name__)
RECEIVE_BYTES = 65536


@dataclass(frozen=True)
class RigidBodyNames:
    """Motive rigid body names of the receiver's hands and (optionally) the object."""

    left: str = "receiver_left_hand"
    right: str = "receiver_right_hand"
    object: str | None = "object"


@dataclass(frozen=True, eq=False)
class NatNetClientConfig:
    """Where Motive is and how to read it. ``data_port=0`` binds any free port (tests)."""

    server_address: str = "127.0.0.1"
    local_address: str = "0.0.0.0"
    command_port: int = DEFAULT_COMMAND_PORT
    data_port: int = DEFAULT_DATA_PORT
    multicast: bool = True
    multicast_group: str = DEFAULT_MULTICAST_GROUP
    requested_version: NatNetVersion = NatNetVersion(4, 1)
    names: RigidBodyNames = field(default_factory=RigidBodyNames)
    calibration: MotiveToRobot = field(default_factory=MotiveToRobot)
    handshake_timeout_s: float = 2.0
    stale_after_s: float = 0.2
    keepalive_interval_s: float = 1.0
    hold_when_untracked: bool = False  # True: repeat the last good hands marked stale; False: skip

    def __post_init__(self) -> None:
        for name in ("command_port", "data_port"):
            port = getattr(self, name)
            if not 0 <= port <= 65535:
                raise ConfigError(f"{name} must be in [0, 65535], got {port}")
        for name in ("handshake_timeout_s", "stale_after_s", "keepalive_interval_s"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"{name} must be > 0 s, got {getattr(self, name)!r}")


@dataclass
class NatNetCounters:
    """What the client saw; a service publishes these with its stats."""

    frames: int = 0  # NAT_FRAMEOFDATA packets decoded
    untracked: int = 0  # newest frames skipped (or held) because a hand was not tracked
    malformed: int = 0  # packets that failed to decode
    other: int = 0  # packets of other message types
    stale_events: int = 0  # times the stream went quiet for longer than stale_after_s


class NatNetClient(MocapSource):
    """Opens the sockets on construction; call :meth:`connect` before polling frames."""

    def __init__(self, config: NatNetClientConfig | None = None) -> None:
        self.config = config or NatNetClientConfig()
        self.counters = NatNetCounters()
        self.server: ServerInfo | None = None
        self.models = ModelDefinitions()
        self._ids: dict[str, int] = {}
        self._last_data_s: float | None = None
        self._last_keepalive_s: float | None = None
        self._stale = False
        self._held: MocapFrame | None = None
        self._logged: set[str] = set()
        try:
            self._command = self._open_command_socket()
            self._data = self._open_data_socket()
        except OSError as error:
            raise NatNetConnectionError(f"cannot open NatNet sockets: {error}") from error

    @property
    def data_address(self) -> tuple[str, int]:
        """The (host, port) the data socket is bound to."""
        host, port = self._data.getsockname()[:2]
        return str(host), int(port)

    def _open_command_socket(self) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((self.config.local_address, 0))
        sock.setblocking(False)
        return sock

    def _open_data_socket(self) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if self.config.multicast:
            sock.bind(("", self.config.data_port))
            membership = socket.inet_aton(self.config.multicast_group) + socket.inet_aton(self.config.local_address)
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
        else:
            sock.bind((self.config.local_address, self.config.data_port))
        sock.setblocking(False)
        return sock

    def _send(self, packet: bytes) -> None:
        self._command.sendto(packet, (self.config.server_address, self.config.command_port))

    def connect(self) -> ServerInfo:
        """Handshake: server info (version), then model definitions (names -> ids)."""
        self._send(build_connect(self.config.requested_version))
        self.server = self._await(NAT_SERVERINFO, "NAT_SERVERINFO")  # type: ignore[assignment]
        self.server.natnet_version.check_supported()
        self._send(build_request_modeldef())
        self._await(NAT_MODELDEF, "NAT_MODELDEF")
        if missing := self._missing_names():
            known = ", ".join(sorted(self._ids)) or "none"
            raise NatNetConnectionError(f"Motive streams no rigid body named {missing}; known: {known}")
        LOG.info("connected to %s %s, NatNet %s", self.server.app_name, self.server.app_version,
                 self.server.natnet_version)
        return self.server

    def _await(self, message_id: int, label: str) -> object:
        deadline = time.monotonic() + self.config.handshake_timeout_s
        while (remaining := deadline - time.monotonic()) > 0.0:
            ready, _, _ = select.select([self._command, self._data], [], [], remaining)
            for sock in ready:
                for packet in self._drain(sock):
                    received = self._handle(packet)
                    if received is not None and received[0] == message_id:
                        return received[1]
        raise NatNetConnectionError(
            f"no {label} from {self.config.server_address}:{self.config.command_port} within "
            f"{self.config.handshake_timeout_s} s (is Motive streaming, unicast/multicast as configured?)"
        )

    @staticmethod
    def _drain(sock: socket.socket) -> list[bytes]:
        packets = []
        while True:
            try:
                packets.append(sock.recv(RECEIVE_BYTES))
            except (BlockingIOError, InterruptedError):
                return packets

    def _handle(self, packet: bytes) -> tuple[int, object] | None:
        """Decode one packet; returns (message id, decoded) or None if dropped."""
        try:
            message_id, payload = parse_header(packet)
            if message_id == NAT_SERVERINFO:
                return message_id, parse_server_info(payload)
            if self.server is None:
                self.counters.other += 1
                return None
            version = self.server.natnet_version
            if message_id == NAT_MODELDEF:
                self.models = parse_model_def(payload, version)
                self._ids = self.models.rigid_body_ids()
                if missing := self._missing_names():
                    self._log_once("names", f"Motive streams no rigid body named {missing}")
                return message_id, self.models
            if message_id == NAT_FRAMEOFDATA:
                frame = parse_frame_of_data(payload, version)
                self.counters.frames += 1
                return message_id, frame
        except NatNetProtocolError as error:
            self.counters.malformed += 1
            self._log_once("malformed", f"dropping malformed NatNet packet: {error}")
            return None
        self.counters.other += 1
        return None

    def _missing_names(self) -> list[str]:
        names = self.config.names
        return [name for name in (names.left, names.right) if name not in self._ids]

    def _log_once(self, kind: str, message: str) -> None:
        if kind not in self._logged:
            self._logged.add(kind)
            LOG.warning(message)

    def is_stale(self, now_s: float) -> bool:
        """True when no tracked frame has arrived for longer than ``stale_after_s``."""
        return self._last_data_s is None or now_s - self._last_data_s > self.config.stale_after_s

    def next_frame(self, now_s: float, *, scene: ObjectObservation | None = None) -> MocapFrame | None:
        """The newest frame received since the last call, in the robot frame; ``scene`` is ignored."""
        self._keep_alive(now_s)
        newest: FrameOfData | None = None
        for sock in (self._command, self._data):
            for packet in self._drain(sock):
                received = self._handle(packet)
                if received is not None and received[0] == NAT_FRAMEOFDATA:
                    newest = received[1]  # type: ignore[assignment]
                    if newest.timing.tracked_models_changed:
                        self._send(build_request_modeldef())
        frame = self._convert(newest, now_s) if newest is not None else None
        stale = self.is_stale(now_s)
        if stale and not self._stale:
            self.counters.stale_events += 1
            self._log_once("stale", f"NatNet stream stale: nothing tracked for > {self.config.stale_after_s} s")
        self._stale = stale
        return frame

    def _keep_alive(self, now_s: float) -> None:
        due = self._last_keepalive_s is None or now_s - self._last_keepalive_s >= self.config.keepalive_interval_s
        if not self.config.multicast and self.server is not None and due:
            self._send(build_keepalive())
            self._last_keepalive_s = now_s

    def _tracked(self, frame: FrameOfData, name: str | None) -> RigidBody | None:
        body_id = self._ids.get(name) if name is not None else None
        body = frame.rigid_body(body_id) if body_id is not None else None
        return body if body is not None and body.tracking_valid else None

    def _convert(self, frame: FrameOfData, now_s: float) -> MocapFrame | None:
        names = self.config.names
        left, right = self._tracked(frame, names.left), self._tracked(frame, names.right)
        if left is None or right is None:
            self.counters.untracked += 1
            if self.config.hold_when_untracked and self._held is not None:
                held = self._held
                return MocapFrame(time_s=now_s, left=held.left, right=held.right, object=held.object, stale=True)
            return None
        item = self._tracked(frame, names.object)
        to_robot = self.config.calibration.position
        result = MocapFrame(
            time_s=now_s,
            left=to_robot(left.position_m),
            right=to_robot(right.position_m),
            object=None if item is None else to_robot(np.asarray(item.position_m)),
        )
        self._held = result
        self._last_data_s = now_s
        return result

    def counts(self) -> dict[str, int]:
        """The client's counters as ``natnet_<name>``."""
        return {f"natnet_{name}": value for name, value in asdict(self.counters).items()}

    def close(self) -> None:
        """Close both sockets (the client is not reusable afterwards)."""
        self._command.close()
        self._data.close()
