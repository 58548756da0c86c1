"""``handover check`` on the golden recordings: exact as recorded, and it finds deliberate changes.

"Exact" means within :data:`CROSS_CPU_M`: on the machine that recorded a golden the
stages rebuild it bit for bit, but another CPU's numeric kernels round differently in the
last bits (measured on an AMD EPYC against goldens recorded on an Intel Xeon: 2e-14 in the
HSMM's phases, 3e-17 m in the baseline, 7.5e-11 rad in the IK's QP solution). A changed
configuration value moves its stage by orders of magnitude more.
"""

from __future__ import annotations

import json
from pathlib import Path

import msgpack
import pytest

from services.cli.app import main
from shared.contract import decode_for_key
from shared.recording import LoggedSample, McapLog
from shared.recording.check import check_recording
from shared.recording.reading import load_recording
from tests.conftest import run_cli

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
HSMM = GOLDEN / "hsmm-clothes.mcap"
BASELINE = GOLDEN / "baseline-book.mcap"
STAGE_KEYS = ("plan/hands", "plan/grip", "robot/command")
CROSS_CPU_M = 1e-9  # the check's default tolerance; what rounding on another CPU stays within


def _stages(report) -> dict[str, object]:
    return {stage.topic: stage for stage in report.stages}


@pytest.mark.parametrize(("golden", "controller"), [(HSMM, "hsmm"), (BASELINE, "baseline")])
def test_a_golden_recording_rebuilds_exactly(golden, controller):
    report = check_recording(golden)
    assert report.ok, report.as_dict()
    stages = _stages(report)
    assert set(stages) == set(STAGE_KEYS)
    assert stages["plan/hands"].service == controller
    for stage in stages.values():
        assert stage.stats.compared == stage.outputs > 50
        assert stage.stats.max <= CROSS_CPU_M and not stage.skipped
    assert report.problems == []


@pytest.mark.parametrize(
    ("override", "service"),
    [("planning.max_accel_mps2=3.0", "hsmm"), ("grip.step_max_m=0.0015", "grip"), ("ik.position_weight=50", "ik")],
)
def test_a_changed_config_value_fails_and_names_the_stage_it_changes(override, service):
    report = check_recording(HSMM, overrides=[override])
    assert not report.ok
    first = report.first_diverging
    assert first.service == service
    assert first.stats.first.difference > 1e-9
    # every other stage is fed its own recorded inputs: still exact
    others = [stage for stage in report.stages if stage.service != service]
    assert len(others) == 2 and all(stage.stats.max <= CROSS_CPU_M for stage in others)


def _cli(capsys, *args: str) -> tuple[int, str]:
    code = main(list(args))
    return code, capsys.readouterr().out


def test_the_check_command_exits_1_and_says_which_stage_diverged_first(capsys):
    exact = run_cli("check", str(HSMM), "--json")  # once as a process: the entry point itself
    assert exact.returncode == 0, exact.stderr
    assert json.loads(exact.stdout)["ok"] is True
    code, out = _cli(capsys, "check", str(HSMM), "--json", "--set", "hsmm.max_speed_mps=0.2")
    assert code == 1
    result = json.loads(out)
    assert result["first_diverging_stage"]["service"] == "hsmm"
    assert result["first_diverging_stage"]["key"] == "handover/demo/plan/hands"
    assert result["first_diverging_stage"]["difference"] > 1e-9
    code, out = _cli(capsys, "check", str(HSMM), "--set", "hsmm.max_speed_mps=0.2", "--tolerance", "1.0")
    assert code == 0 and "within tolerance" in out


def test_a_truncated_recording_says_so_and_checks_what_it_holds(tmp_path):
    data = HSMM.read_bytes()
    cut = tmp_path / "killed.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    report = check_recording(cut)
    assert any("ends early" in problem and "killed" in problem for problem in report.problems), report.problems
    assert report.ok
    assert 0 < report.checked < check_recording(HSMM).checked


def _copy_with(tmp_path: Path, name: str, extra: list[LoggedSample], *, keep=lambda sample: True) -> Path:
    """The golden hsmm recording with ``extra`` samples appended (and only samples ``keep`` accepts)."""
    recording = load_recording(HSMM)
    path = tmp_path / name
    log = McapLog(path)
    for metadata_name, metadata in recording.metadata.items():
        log.write_metadata(metadata_name, metadata)
    for sample in recording.samples:
        if keep(sample):
            log.write(sample)
    for sample in extra:
        log.write(sample)
    log.close()
    return path


def test_invalid_payloads_and_another_contract_version_are_reported_and_the_rest_checked(tmp_path):
    samples = load_recording(HSMM).samples
    last = samples[-1].log_time_ns
    plan = next(sample for sample in samples if sample.key.endswith("/plan/hands"))
    future = {**msgpack.unpackb(plan.data), "v": 2}
    path = _copy_with(tmp_path, "mixed.mcap", [
        LoggedSample("handover/demo/mocap/receiver", last + 1, b"\xc1 not msgpack"),
        LoggedSample("handover/demo/robot/state", last + 2, msgpack.packb({"v": 1, "q": [0.0] * 3})),
        LoggedSample("handover/demo/plan/hands", last + 3, msgpack.packb(future)),
    ])
    report = check_recording(path)
    problems = "\n".join(report.problems)
    assert "handover/demo/mocap/receiver: 1 invalid payloads" in problems
    assert "handover/demo/robot/state: 1 invalid payloads" in problems
    assert "1 messages of contract v2: this build speaks v1" in problems
    assert report.ok and report.checked == check_recording(HSMM).checked


def test_a_recording_of_another_contract_version_is_not_passed_as_checked(tmp_path, capsys):
    def v2(sample: LoggedSample) -> LoggedSample:
        return LoggedSample(sample.key, sample.log_time_ns, msgpack.packb({**msgpack.unpackb(sample.data), "v": 2}))

    samples = [v2(sample) for sample in load_recording(HSMM).samples]
    path = _copy_with(tmp_path, "v2.mcap", samples, keep=lambda sample: False)
    report = check_recording(path)
    assert not report.ok and report.checked == 0
    assert any(f"{len(samples)} messages of contract v2" in problem for problem in report.problems)
    code, out = _cli(capsys, "check", str(path))
    assert code == 1 and "contract v2" in out and "nothing could be checked" in out


def test_outputs_whose_inputs_are_missing_are_skipped_with_the_reason(tmp_path):
    dropped = {"seq": None}

    def keep(sample: LoggedSample) -> bool:  # lose one robot/state the planner used
        if sample.key.endswith("/robot/state") and dropped["seq"] is None:
            seq = decode_for_key(sample.key, sample.data).seq
            if seq >= 20:
                dropped["seq"] = seq
                return False
        return True

    report = check_recording(_copy_with(tmp_path, "lost.mcap", [], keep=keep))
    planning = _stages(report)["plan/hands"]
    reasons = " ".join(planning.skipped)
    assert "names a robot/state the recording does not hold" in reasons
    assert "state before it is unknown" in reasons  # the planner's state after a lost step is unknown
    assert planning.stats.max <= CROSS_CPU_M and planning.stats.compared > 10


def test_a_recording_without_configuration_is_rebuilt_with_the_recorders_and_says_so(tmp_path):
    recording = load_recording(HSMM)
    path = tmp_path / "bare.mcap"
    log = McapLog(path)
    log.write_metadata("handover/recording", recording.metadata["handover/recording"])
    for sample in recording.samples:
        log.write(sample)
    log.close()
    report = check_recording(path)
    assert report.ok
    assert any("does not say what hsmm ran with" in problem for problem in report.problems)


def test_a_model_file_that_changed_since_the_recording_is_named(tmp_path):
    recording = load_recording(HSMM)
    path = tmp_path / "other-model.mcap"
    log = McapLog(path)
    for name, metadata in recording.metadata.items():
        if name == "config/hsmm":
            provenance = json.loads(metadata["json"])
            provenance["files"]["hsmm.model"]["sha256"] = "0" * 64
            metadata = {"json": json.dumps(provenance)}
        log.write_metadata(name, metadata)
    for sample in recording.samples:
        log.write(sample)
    log.close()
    report = check_recording(path)
    assert any(problem.startswith("hsmm: hsmm.model = models/hsmm/default.npz has changed since the recording")
               for problem in report.problems), report.problems
