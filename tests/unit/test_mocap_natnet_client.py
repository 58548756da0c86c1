"""The live client against a fake Motive on loopback (unicast)."""

from __future__ import annotations

import socket
import struct
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from shared.mocap.calibration import MotiveToRobot
from shared.mocap.errors import NatNetConnectionError
from shared.mocap.natnet import NAT_CONNECT, NAT_KEEPALIVE, NAT_REQUEST_MODELDEF, NatNetVersion
from shared.mocap.natnet_client import NatNetClient, NatNetClientConfig, RigidBodyNames
from shared.mocap.source import MocapFrame
from tests.unit.test_mocap_natnet import counted, modeldef_payload, packet, rigid_body_bytes

V41 = NatNetVersion(4, 1)


def server_info_packet() -> bytes:
    payload = b"Motive".ljust(256, b"\x00") + bytes([3, 1, 0, 0, 4, 1, 0, 0])
    payload += struct.pack("<QHB", 10_000_000, 1511, 0) + bytes(4)
    return packet(1, payload)


def frame_packet(number: int, left_valid: bool = True) -> bytes:
    """NatNet 4.1 frame: rigid bodies 11 (left), 12 (right), no object body, Motive y up."""
    out = struct.pack("<i", number) + counted(0, b"", True) + counted(0, b"", True)
    bodies = rigid_body_bytes(11, (0.6, 1.1, 0.2), left_valid) + rigid_body_bytes(12, (0.6, 1.1, -0.2), True)
    out += counted(2, bodies, True)
    for _ in range(5):  # skeletons, assets, labeled markers, force plates, devices
        out += counted(0, b"", True)
    out += struct.pack("<IIdQQQII", 0, 0, number / 120.0, 0, 0, 0, 0, 0) + struct.pack("<hi", 0, 0)
    return packet(7, out)


class FakeMotive:
    """Answers the command channel: NAT_CONNECT -> server info, model request -> model def."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.received: list[int] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                data, address = self.sock.recvfrom(65536)
            except TimeoutError:
                continue
            message_id = struct.unpack_from("<H", data)[0]
            self.received.append(message_id)
            if message_id == NAT_CONNECT:
                self.sock.sendto(server_info_packet(), address)
            elif message_id == NAT_REQUEST_MODELDEF:
                self.sock.sendto(packet(5, modeldef_payload(V41)), address)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self.sock.close()


@pytest.fixture
def motive() -> Iterator[FakeMotive]:
    server = FakeMotive()
    yield server
    server.close()


def make_client(port: int, **overrides: object) -> NatNetClient:
    settings: dict[str, object] = {
        "server_address": "127.0.0.1",
        "local_address": "127.0.0.1",
        "command_port": port,
        "data_port": 0,
        "multicast": False,
        "handshake_timeout_s": 1.0,
    }
    config = NatNetClientConfig(**{**settings, **overrides})  # type: ignore[arg-type]
    return NatNetClient(config)


def poll(client: NatNetClient, now_s: float, timeout_s: float = 1.0) -> MocapFrame | None:
    """Poll until a frame arrives (UDP on loopback is fast but not instant)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        frame = client.next_frame(now_s)
        if frame is not None:
            return frame
        time.sleep(0.002)
    return None


def test_handshake_and_frames_in_robot_frame(motive: FakeMotive) -> None:
    offset = np.array([0.1, 0.0, 0.0])
    with make_client(motive.port, calibration=MotiveToRobot(translation_m=offset)) as client:
        info = client.connect()
        assert info.natnet_version == V41 and info.app_name == "Motive"
        assert client.models.rigid_body_ids()["receiver_left_hand"] == 11
        sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sender.sendto(frame_packet(1), client.data_address)
        frame = poll(client, now_s=10.0)
        assert frame is not None and not frame.stale and frame.time_s == 10.0
        # Motive (x, y, z) -> robot (x, -z, y) + offset; the receiver's left is on -y.
        np.testing.assert_allclose(frame.left, [0.7, -0.2, 1.1], atol=1e-6)
        np.testing.assert_allclose(frame.right, [0.7, 0.2, 1.1], atol=1e-6)
        assert frame.object is None  # no rigid body named "object" is defined
        assert not client.is_stale(10.1)

        sender.sendto(frame_packet(2, left_valid=False), client.data_address)
        deadline = time.monotonic() + 1.0
        while client.counters.frames < 2 and time.monotonic() < deadline:
            assert client.next_frame(10.05) is None
            time.sleep(0.002)
        assert client.counters.untracked == 1
        assert client.next_frame(10.5) is None and client.is_stale(10.5)
        assert client.counters.stale_events == 1
        sender.sendto(b"\x07\x00\xff\x00garbage", client.data_address)
        deadline = time.monotonic() + 1.0
        while client.counters.malformed == 0 and time.monotonic() < deadline:
            client.next_frame(10.6)
            time.sleep(0.002)
        assert client.counters.malformed == 1
        counts = client.counts()  # what the mocap service adds to its stats
        assert counts["natnet_malformed"] == 1 and counts["natnet_untracked"] == 1
        assert set(counts) == {"natnet_frames", "natnet_untracked", "natnet_malformed", "natnet_other",
                               "natnet_stale_events"}
        sender.close()
    assert NAT_KEEPALIVE in motive.received


def test_untracked_hand_can_hold_the_last_frame_marked_stale(motive: FakeMotive) -> None:
    with make_client(motive.port, hold_when_untracked=True) as client:
        client.connect()
        sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sender.sendto(frame_packet(1), client.data_address)
        good = poll(client, 1.0)
        sender.sendto(frame_packet(2, left_valid=False), client.data_address)
        held = poll(client, 1.01)
        sender.close()
    assert good is not None and held is not None and held.stale
    np.testing.assert_array_equal(held.left, good.left)


def test_no_server_raises_connection_error() -> None:
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent.bind(("127.0.0.1", 0))
    try:
        with make_client(silent.getsockname()[1], handshake_timeout_s=0.2) as client:
            with pytest.raises(NatNetConnectionError, match="no NAT_SERVERINFO"):
                client.connect()
    finally:
        silent.close()


def test_missing_rigid_body_name_lists_the_known_ones(motive: FakeMotive) -> None:
    with make_client(motive.port, names=RigidBodyNames(left="lh", right="receiver_right_hand")) as client:
        with pytest.raises(NatNetConnectionError, match="receiver_left_hand"):
            client.connect()


def test_multicast_data_socket_receives_group_traffic(motive: FakeMotive) -> None:
    group = "239.255.42.99"
    try:
        client = make_client(motive.port, multicast=True, multicast_group=group)
    except NatNetConnectionError as error:
        pytest.skip(f"multicast unavailable here: {error}")
    with client:
        client.connect()
        sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sender.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
        sender.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        try:
            sender.sendto(frame_packet(1), (group, client.data_address[1]))
        except OSError as error:
            pytest.skip(f"cannot send multicast here: {error}")
        frame = poll(client, 1.0, timeout_s=0.5)
        sender.close()
        if frame is None:
            pytest.skip("no multicast route on loopback in this environment")
        np.testing.assert_allclose(frame.right, [0.6, 0.2, 1.1], atol=1e-6)
