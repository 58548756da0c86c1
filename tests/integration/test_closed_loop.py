"""Full closed-loop handovers: router + every service as separate processes over real Zenoh.

Each case runs ``handover demo`` exactly as the README's main job does, then
checks what the simulated physics says happened.
"""

from __future__ import annotations

import json

import pytest

from tests.conftest import run_cli

pytestmark = [pytest.mark.integration, pytest.mark.slow]


@pytest.mark.parametrize(
    ("controller", "height_m"),
    [("hsmm", 1.55), ("hsmm", 1.95), ("baseline", 1.55), ("baseline", 1.95)],
)
def test_closed_loop_handovers_succeed_without_drops(tmp_path, controller, height_m):
    result = run_cli(
        "demo", "--handovers", "2", "--controller", controller, "--receiver-height", str(height_m),
        "--objects", "clothes,book", "--out", str(tmp_path), "--json", timeout_s=400,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads(result.stdout)
    assert summary["handovers"] == 2
    assert summary["succeeded"] == 2, summary["per_handover"]
    assert summary["dropped"] == 0
    assert summary["human_likeness"]["n_handovers"] == 2
    assert summary["latency_ms"]["p50"] is not None
    assert all(code == 0 for code in summary["exit_codes"].values()), summary["exit_codes"]
    assert (tmp_path / "report.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "summary.json").read_text())["succeeded"] == 2
    assert summary["grip_width_err_mm"]["max"] < 1.0, summary["per_handover"]


# The human givers' pace: peak hand speed while holding over theirs (0.51 m/s, model card),
# the median over the handovers; issue 9's target is 0.8 at both heights. Over 10 handovers
# (what this test runs) against receivers paced like the data's (start 0.57 s, peak 0.98 m/s)
# it measured 1.02 at both heights with the bases tilted 0.35 rad (0.97-1.08 in eight runs of
# nearby set-ups: the old rest posture, other holding postures); before the tilt the tall
# receiver's reach folded the arms into their speed limits and 1.95 m got 0.69-0.81
# (docs/robot.md). It scatters by about +-0.07 between runs.
HUMAN_PACE = 0.8


@pytest.mark.parametrize("height_m", [1.55, 1.95])
def test_hsmm_hands_over_at_a_human_givers_pace(tmp_path, height_m):
    result = run_cli(
        "demo", "--handovers", "10", "--controller", "hsmm", "--receiver-height", str(height_m),
        "--objects", "clothes,book", "--out", str(tmp_path), "--json", timeout_s=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads(result.stdout)
    assert summary["succeeded"] == 10, summary["per_handover"]
    likeness = summary["human_likeness"]
    assert 0.6 <= likeness["reach_duration_ratio"] <= 1.4, likeness
    # where people of these statures meet (measured within 1.3 cm median; before, +3 cm at 1.55 m and -10 cm at 1.95 m)
    assert likeness["transfer_height_abs_error_m"] <= 0.05, likeness
    # the synthetic receivers themselves reach like the data's people (measured 1.17)
    assert 0.75 <= likeness["receiver_peak_speed_ratio"] <= 1.35, likeness
    # The pace is on the simulator's clock, which the receiver follows (mocap.clock: sim), so
    # a machine that cannot keep real time slows person and arms alike (the figures above:
    # the simulator at 0.81-0.91x real time).
    assert summary["mocap_clock"] == "sim"
    real_time = summary["sim_real_time_factor"]
    assert likeness["peak_speed_ratio"] >= HUMAN_PACE, (likeness, f"sim at {real_time:.2f}x real time")


def test_demo_records_an_mcap_that_info_can_read(tmp_path):
    recording = tmp_path / "demo.mcap"
    result = run_cli("demo", "--handovers", "1", "--record", str(recording), "--out", str(tmp_path),
                     "--json", timeout_s=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert json.loads(result.stdout)["recording"] == str(recording)
    info = json.loads(run_cli("info", str(recording), "--json").stdout)
    channels = info["channels"]
    for key in ("mocap/receiver", "robot/state", "plan/hands", "plan/grip", "robot/command",
                "event/handover_end"):
        assert channels[f"handover/demo/{key}"]["messages"] > 0, key
        assert channels[f"handover/demo/{key}"]["invalid"] == 0, key


def _command_lines() -> list[str]:
    import subprocess

    return subprocess.run(["ps", "-ww", "-eo", "args"], capture_output=True, text=True, check=True).stdout.splitlines()


def test_sigterm_to_the_demo_stops_every_service_it_started(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import REPO

    recording = tmp_path / "stopped.mcap"
    demo = subprocess.Popen([sys.executable, "-m", "services.cli", "demo", "--handovers", "50", "--record",
                             str(recording), "--out", str(tmp_path), "--json"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "logs" / "sim.log").exists():  # the last service to start
            assert demo.poll() is None and time.monotonic() < deadline, demo.stderr.read()[-2000:]
            time.sleep(0.5)
        recorder = next(line for line in _command_lines() if "services.recorder" in line and str(recording) in line)
        endpoint = recorder.split("--connect ")[1].split()[0]  # every service of this cell connects to it
        demo.send_signal(signal.SIGTERM)
        demo.communicate(timeout=60)
    finally:
        if demo.poll() is None:
            demo.kill()
    assert demo.returncode == 130
    assert [line for line in _command_lines() if endpoint in line] == []


def _egl_problem() -> str | None:
    """Why offscreen EGL rendering cannot work here, or None when it can."""
    import os
    import subprocess
    import sys

    probe = subprocess.run(
        [sys.executable, "-c", "import mujoco; mujoco.GLContext(8, 8).make_current()"],
        env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True, timeout=60,
    )
    return None if probe.returncode == 0 else probe.stderr.strip()[-300:]


def test_demo_renders_a_video_on_request(tmp_path):
    problem = _egl_problem()
    if problem is not None:
        pytest.skip(f"no offscreen OpenGL (MUJOCO_GL=egl): {problem}")
    result = run_cli("demo", "--handovers", "1", "--video", "--out", str(tmp_path), "--json", timeout_s=300)
    assert result.returncode == 0, result.stderr[-3000:]
    video = tmp_path / "handover.mp4"
    summary = json.loads(result.stdout)
    assert summary["video"] == str(video)
    # frames are taken on the sim's clock: a sim slower than real time (seen: 0.3x while it
    # also renders) simulates a shorter handover against the wall-clock receiver
    handover_s = summary["per_handover"][0]["duration_s"]
    import av

    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        frames = sum(1 for _ in container.decode(stream))
        assert (stream.width, stream.height) == (640, 480) and float(stream.average_rate) >= 20
        assert frames >= 0.9 * 20 * handover_s > 5  # the whole handover, at 20 fps of simulated time
