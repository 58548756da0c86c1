"""The lab topology on loopback: two meshed routers stand for two hosts, services split between them."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from shared.bus import BusConfig, Node, open_client_session
from shared.contract import HandsPlan, RobotCommand, RobotState
from services.cli.demo.cell import wait_for_services
from shared.kinematics import BimanualIK
from shared.robot import rest_posture
from tests.conftest import REPO, Processes, free_port, wait_for_port
from tests.integration.test_robot_services import _state, _wait_for

pytestmark = pytest.mark.integration


def _router(listen: str, *mesh: str) -> subprocess.Popen:
    args = [a for endpoint in mesh for a in ("--mesh", endpoint)]
    process = subprocess.Popen([sys.executable, "-m", "services.router", "--listen", listen, *args],
                               cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for_port(int(listen.rsplit(":", 1)[1]))
    return process


def _until_the_route_carries_commands(node: Node, publish_state, publish_plan, state, timeout_s: float = 30.0) -> None:  # type: ignore[no-untyped-def]
    """Liveliness tokens cross the mesh before every data subscription has: samples
    published in between are lost (a 1-in-3 failure with one plan sent and a 30 s wait).
    Send state and plan until a command comes back; the test proper starts from there."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        publish_state.put(state)
        publish_plan.put(HandsPlan(left=list(state.hands.left), right=list(state.hands.right), phase=[1.0, 0.0, 0.0]))
        received = node.receive(timeout_s=0.5)
        if received is not None and isinstance(received.message, RobotCommand):
            while node.receive(timeout_s=0.3) is not None:  # drain the answers to the other tries
                pass
            return
    raise AssertionError(f"no RobotCommand across the mesh within {timeout_s} s")


def test_services_on_the_other_router_serve_this_one():
    host_a, host_b = (f"tcp/127.0.0.1:{free_port()}" for _ in range(2))
    routers = [_router(host_a)]
    routers.append(_router(host_b, host_a))  # the second host's router links to the first
    robot_host = Processes(host_b, cell="meshcell")
    try:
        robot_host.service("grip")
        robot_host.service("ik")
        ik = BimanualIK()
        state = _state(rest_posture(), ik)
        with Node("probe", BusConfig(cell="meshcell", connect=(host_a,))) as node:
            node.subscribe(RobotCommand)
            publish_state, publish_plan = node.publisher(RobotState), node.publisher(HandsPlan)
            wait_for_services(node.session, "meshcell", ["grip", "ik"])  # liveliness crosses the mesh
            _until_the_route_carries_commands(node, publish_state, publish_plan, state)
            commands = []
            for _ in range(10):
                publish_state.put(state)
                plan = publish_plan.put(HandsPlan(left=list(state.hands.left), right=list(state.hands.right),
                                                  phase=[1.0, 0.0, 0.0]))
                command = _wait_for(node, RobotCommand)
                assert command.origin == pytest.approx(plan.origin)
                commands.append(command)
        assert all([row[0] for row in c.trace] == ["grip", "ik"] for c in commands)
        assert np.allclose(commands[-1].q, rest_posture(), atol=0.05)  # the arm holds where it is
    finally:
        robot_host.stop_all()
        for router in routers:
            router.send_signal(signal.SIGTERM)
            router.wait(timeout=10)


def _linked_peers(router_of_each: list[str]) -> list[set[str]]:
    """Open one peer-mode session per router endpoint given, wait for gossip, and return
    which of the others each one has a direct link to (their Zenoh ids)."""
    sessions = [open_client_session(BusConfig(connect=(endpoint,), zenoh_config="zenoh/service-peer.json5"))
                for endpoint in router_of_each]
    try:
        ids = [str(s.info.zid()) for s in sessions]
        deadline = time.monotonic() + 5.0
        while True:
            linked = [{str(z) for z in s.info.peers_zid()} & set(ids) for s in sessions]
            if all(linked) or time.monotonic() > deadline:
                return linked
            time.sleep(0.1)
    finally:
        for session in sessions:
            session.close()


def test_peers_link_directly_behind_one_router_but_not_across_the_mesh():
    """Peer mode pays where services share a router: gossip tells each peer of the others and
    they link directly. Behind two meshed routers it reaches one hop only, so peers on
    different hosts never link directly and their samples keep the routers' hop (what the
    mesh cases of bench_pipeline.py measure, docs/topology.md)."""
    host_a, host_b = (f"tcp/127.0.0.1:{free_port()}" for _ in range(2))
    routers = [_router(host_a)]
    routers.append(_router(host_b, host_a))
    try:
        same = _linked_peers([host_a, host_a])
        assert same[0] and same[1], "two peers on one router found no direct link within 5 s"
        across = _linked_peers([host_a, host_b])
        assert across == [set(), set()]
    finally:
        for router in routers:
            router.send_signal(signal.SIGTERM)
            router.wait(timeout=10)
