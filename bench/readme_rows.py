"""README "Measured" rows of the demo and real-time benches, regenerated from their JSON results.

Only these rows are touched (found by their first cell; a missing one is added after the
end-to-end row), so the other benches' rows stay as their owners wrote them.
Usage: python bench/readme_rows.py [--write]   (without --write: print the rows)
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path

from common import RESULTS_DIR

README = Path(__file__).resolve().parents[1] / "README.md"
END_TO_END = "mocap → `robot/command`, all services + sim, 120 Hz (p50 / p99)"


def _load(name: str) -> dict:
    return json.loads((RESULTS_DIR / f"{name}.json").read_text(encoding="utf-8"))


def _loads(*values: list[float]) -> str:
    flat = [v for value in values for v in value]
    return f"{min(flat):g}-{max(flat):g}" if flat else "?"


def _load_at_write(data: dict) -> str:
    """The load average a micro-benchmark recorded as it wrote its results."""
    return _loads(data["machine"].get("load_average_at_write", []))


def _steal(rows: list[dict]) -> str:
    """The hypervisor's share of the machine over the measured windows (older results lack it)."""
    values = [r["steal_percent_during"] for r in rows if "steal_percent_during" in r]
    return f", hypervisor steal {min(values):g}-{max(values):g}%" if values else ""


def _ms(pair: dict) -> str:
    return f"{pair['p50']:.1f} / {pair['p99']:.1f} ms"


def startup() -> str:
    data = _load("startup")
    services = data["services"]
    figures = ", ".join(f"{name} {row['launch_to_token_ms']['p50'] / 1e3:.2f} / {row['launch_to_token_ms']['max'] / 1e3:.2f}"
                        for name, row in services.items() if name != "floor")
    load = _loads(data["load_average"]["before"][:1], data["load_average"]["after"][:1])
    return (f"| service start-up: launch → liveliness token on a loopback router (p50 / max of {data['repeat']}, s) | "
            f"{figures}; a bare peer process (interpreter, zenoh, one token) "
            f"{services['floor']['launch_to_token_ms']['p50'] / 1e3:.2f}; target {data['target_ms'] / 1e3:g} s; "
            f"load average {load} | `bench/bench_startup.py` |")


def _sent(row: dict) -> str:
    """How many of the frames the rate asked for the source sent: a synthetic receiver runs on
    the simulator's clock, so a cell whose simulator falls behind real time sends fewer, and
    its latency is that of a lighter load."""
    return f"{row['frames_seen']} of {row['frames_expected']} frames sent"


def _slow(case: dict) -> str:
    return (f"{case['mode']} {_ms(case['end_to_end_ms'])} beside a 4-relay floor of {_ms(case['floor_ms'])} "
            f"(p99 ratio {case['ratio_p99_end_to_end_over_floor']}; {_sent(case['per_cell']['cell0'])})")


def _one_router(case: dict) -> bool:
    """One router, hsmm, grip and ik a process each, mocap its own: the default cell."""
    return (case.get("topology", "one router") == "one router"
            and case.get("stage_processes", "one per stage") == "one per stage" and not _mocap_in_sim(case))


def _chained(case: dict) -> bool:
    """hsmm, grip and ik in one process, mocap in its own."""
    return case.get("stage_processes") == "chain" and not _mocap_in_sim(case)


def _mocap_in_sim(case: dict) -> bool:
    return case.get("mocap_process") == "sim"


def pipeline() -> str:
    cases = [c for c in _load("pipeline")["cases"] if c["rate_hz"] <= 120 and _one_router(c)]
    lost = sum(c["verdict"]["frames_without_command"] for c in cases)
    moot = sum(c["verdict"]["at_handover_starts"] for c in cases)
    drops = sum(c["verdict"]["drops"] for c in cases)
    return (f"| {END_TO_END} | {'; '.join(_slow(c) for c in cases)}; {lost} frames without a command "
            f"({moot} inputs moot at handover starts), {drops} stage drops; load average "
            f"{_loads(*(c['load_average_during'] for c in cases))}{_steal(cases)}, see docs/latency.md | "
            f"`bench/bench_pipeline.py` |")


def pipeline_mesh() -> str:
    cases = [c for c in _load("pipeline")["cases"] if c.get("topology") == "mesh"]

    def case(c: dict) -> str:
        ended = c["per_cell"]["cell0"].get("handovers_ended", {})
        return (f"{_slow(c)}, {c['verdict']['drops']} stage drops, handovers "
                f"{', '.join(f'{n} {k}' for k, n in ended.items()) or 'none ended'}")
    return (f"| the lab topology: two linked routers (mocap PC: mocap, hsmm; robot PC: grip, ik, sim), 120 Hz (p50 / p99) | "
            f"{'; '.join(case(c) for c in cases)}; load average "
            f"{_loads(*(c['load_average_during'] for c in cases))}{_steal(cases)}, see docs/topology.md | "
            f"`bench/bench_pipeline.py` |")


def _fast(case: dict) -> str:
    cell, verdict = case["per_cell"]["cell0"], case["verdict"]
    cpu = sum(case["cpu_percent_of_one_core"].values())
    return (f"{case['mode']}: {_sent(cell)}, "
            f"{verdict['frames_without_command']} of those without a command, {verdict['stage_drops']} stage drops "
            f"({', '.join(f'{k} {v}' for k, v in cell['drops'].items() if v) or 'none'})"
            f"{_caught_up(cell)}, p99 {verdict['p99_ms']:.0f} ms{_floor_of(case)}; all processes {cpu:.0f}% of one core")


def _caught_up(cell: dict) -> str:
    """Ticks a source ran late to catch up with the clock (nothing lost; results before
    ``late_ticks`` was counted have none)."""
    late = cell.get("late_ticks")
    return f", {late} ticks run late to catch up" if late else ""


def _floor_of(case: dict) -> str:
    """The floor a fast case was measured with, and where it ran (results before
    ``floor_run`` was recorded ran it beside the cell)."""
    if not case.get("floor_ms"):
        return ""
    where = "alone just before the cell" if case.get("floor_run") == "apart" else "beside it"
    return f", the 4-relay floor {where} {_ms(case['floor_ms'])}"


def pipeline_fast() -> str:
    cases = [c for c in _load("pipeline")["cases"] if c["rate_hz"] > 120 and _one_router(c)]
    rate = cases[0]["rate_hz"] if cases else 1000
    return (f"| the same at {rate:g} Hz for {cases[0]['duration_s']:g} s (target: no frame lost, p99 ≤ 1 frame) | "
            f"{'; '.join(_fast(c) for c in cases)}; load average {_loads(*(c['load_average_during'] for c in cases))}"
            f"{_steal(cases)}; see docs/latency.md | `bench/bench_pipeline.py` |")


def pipeline_chain() -> str:
    cases = [c for c in _load("pipeline")["cases"] if _chained(c)]
    measured = [_slow(c) if c["rate_hz"] <= 120 else f"{c['rate_hz']:g} Hz {_fast(c)}" for c in cases]
    cpu = ", ".join(f"{c['rate_hz']:g} Hz {c['mode']} {c['cpu_percent_of_one_core'].get('cell0/chain', 0):.0f}%"
                    for c in cases)
    return (f"| the same with hsmm, grip and ik in one process (`handover run chain`) | "
            f"{'; '.join(measured)}; the chain process's CPU (% of one core): {cpu}; load average "
            f"{_loads(*(c['load_average_during'] for c in cases))}{_steal(cases)}, see docs/topology.md | "
            f"`bench/bench_pipeline.py` |")


def pipeline_mocap_in_sim() -> str | None:
    """None until a run of ``bench_pipeline.py`` has measured this layout."""
    cases = [c for c in _load("pipeline")["cases"] if _mocap_in_sim(c)]
    if not cases:
        return None
    measured = [_slow(c) if c["rate_hz"] <= 120 else f"{c['rate_hz']:g} Hz {_fast(c)}" for c in cases]
    return (f"| the same chained, with the synthetic person in the simulator's process (`sim --with-mocap`) | "
            f"{'; '.join(measured)}; load average {_loads(*(c['load_average_during'] for c in cases))}"
            f"{_steal(cases)}, see docs/topology.md | `bench/bench_pipeline.py` |")


def cells() -> str:
    data = _load("cells")
    cores = data["machine"]["cpu_count"]
    layouts: dict[str, list[str]] = {}
    bound_from: dict[str, int] = {}  # per layout, the fewest cells that use 90 % of the machine
    for row in data["rows"]:
        layout = row.get("stage_processes", "one-per-stage")
        parts = layouts.setdefault(layout, [])
        if "failed" in row:
            parts.append(f"{row['cells']}: did not start ({row['failed']})")
            continue
        lost = row["frames_without_command"] + sum(row["drops_total"].values())
        cpu = sum(row["cpu_percent_by_kind"].values())
        if cpu >= 90 * cores and layout not in bound_from:
            bound_from[layout] = row["cells"]
        parts.append(f"{row['cells']}: {_ms(row['end_to_end_ms'])}, {_sent(row)}, {lost} lost/dropped, all processes {cpu:.0f}% of one core")
    load = _loads(*(row.get("load_average_during", []) for row in data["rows"]))
    measured = "; ".join(f"{layout.replace('-', ' ')}: {', '.join(parts)}" for layout, parts in layouts.items())
    bound = ", ".join(f"{layout.replace('-', ' ')} from {n} cells" for layout, n in bound_from.items()) or "at no N"
    return (f"| N full cells on one router, {data['rate_hz']:g} Hz, {data['mode']} (p50 / p99 end to end; hsmm, grip "
            f"and ik one process per stage, or per cell) | "
            f"{measured}; load average {load}{_steal(data['rows'])}; CPU-bound (90% of the {cores} cores) {bound}, "
            f"see docs/latency.md | `bench/bench_cells.py` |")


def _likeness(row: dict) -> str:
    like = row["human_likeness"]
    height = like["transfer_height_error_m"]
    return (f"peak speed ratio {like['peak_speed_ratio']:.2f} ({like['peak_speed_mps']:.2f} m/s), reach duration "
            f"ratio {like['reach_duration_ratio']:.2f}, giver share {like['giver_share']:.2f} (humans "
            f"{like['giver_share_human']:.2f}), transfer height {abs(height):.2f} m {'below' if height < 0 else 'above'} "
            f"the human law; the receivers' peak hand speed {like['receiver_peak_speed_ratio']:.2f}x the data's receivers'")


def _handed_over(row: dict) -> str:
    grip = row["grip_width_err_mm"]
    return (f"{row['succeeded']}/{row['handovers']} handed over, {row['dropped']} dropped; grip width error while "
            f"the robot alone holds max {grip['max']:.2f} mm, mean {grip['mean']:.2f} mm")


def demo_hsmm() -> str:
    data = _load("demo")
    row = data["controllers"]["hsmm"]
    return (f"| closed loop, seeded varied receivers (1.55-1.95 m), HSMM, 120 Hz, Franka-like arms | "
            f"{data['handovers_per_controller']} receivers: {_handed_over(row)}; like a human giver: {_likeness(row)}; "
            f"mocap-to-command latency {_ms(row['latency_ms'])}; {row['handover_duration_s']['mean']:.1f} s per "
            f"handover{_clock(row)}; load average {_loads(row.get('load_average_after', []))} | `bench/bench_demo.py` |")


def _clock(row: dict) -> str:
    """Whose clock the receiver (and the measures) ran on, and how fast the simulator kept up."""
    if row.get("mocap_clock") is None:
        return ""
    return (f"; the receiver on the {row['mocap_clock']} clock, the simulator at "
            f"{row['sim_real_time_factor']:.2f}x real time")


def demo_baseline() -> str:
    data = _load("demo")
    row = data["controllers"]["baseline"]
    return (f"| same receivers, baseline (0.5 m/s) | {_handed_over(row)}; {_likeness(row)}; latency "
            f"{_ms(row['latency_ms'])} | `bench/bench_demo.py` |")


def demo_replay() -> str:
    replay = _load("demo").get("replay_held_out")
    if not replay:
        return "| each held-out take's receiver replayed against the HSMM (`--receiver-demo`) | not run | `bench/bench_demo.py` |"
    repeats = replay["repeats"]
    missed = ", ".join(f"{name.split('.')[0]} {'/'.join(f'{r:.2f}' for r in row['rmse_ratios'])}x"
                       for name, row in replay["takes"].items() if row["within_1_5x"] < repeats)
    handed = sum(row["succeeded"] for row in replay["takes"].values())
    return (f"| each held-out take's receiver replayed against the HSMM (`--receiver-demo`) | "
            f"{repeats} replays of each: {handed}/{replay['replays']} handed over; the robot's physical path against "
            f"that take's giver (where the object is held) within 1.5x the offline eval RMSE in "
            f"{replay['within_1_5x']} of {replay['replays']} "
            f"replays, in every replay of {replay['takes_always_within_1_5x']} of {replay['n_takes']} takes (median "
            f"{replay['rmse_ratio_median']:.2f}x{'; not always: ' + missed if missed else ''}) | `bench/bench_demo.py` |")


def hsmm_step() -> str:
    data = _load("hsmm")
    online, batch = data["online_step"], data["reference_full_recompute_step"]
    service = data["online_step_service_config"]
    steps = " / ".join(str(row["steps"]) for row in online)

    def timings(rows: list[dict]) -> str:
        return " / ".join(f"{row['p50_us']:.0f}" for row in rows) + " µs p50, " + \
            " / ".join(f"{row['p99_us']:.0f}" for row in rows) + " µs p99"

    batch_ms = " / ".join(f"{row['p50_us'] / 1e3:.0f}" for row in batch)
    core = data["hsmm_step"]
    return (f"| HSMM online step | the HSMM's step (compiled: emission densities and GMR means of "
            f"{data['model']['input_dim']} features, forward over {data['model']['states']} states, GMR mixture) "
            f"{timings(core['model_rate'])} at {steps} steps, state {core['model_rate'][0]['state_bytes']} bytes "
            f"throughout; at the hsmm service's {service['rate_hz']:g} Hz (D = {service['duration_steps_D']}) "
            f"{timings(core['service_rate'])}; target 50 µs p99. The planner's step around it (features, coupling, "
            f"plan limits, in Python) {timings(online)}; as the service runs it {timings(service['rows'])}; "
            f"recomputing the forward pass instead: {batch_ms} ms; load average {_load_at_write(data)} | `bench/bench_hsmm.py` |")


def grip_step() -> str:
    data = _load("grip")

    def pair(row: dict) -> str:
        return f"{row['p50']:.0f} / {row['p99']:.0f} µs"

    free, binding = data["not_binding"], data["binding"]
    return (f"| grip QP per solve (p50 / p99) | closed form {pair(free['closed_form_formula'])}; `GripStep` fast path "
            f"{pair(free['grip_step_fast_path'])} (target 20 µs); an inequality binding: `GripStep` "
            f"{pair(binding['grip_step_fast_path'])}, the problem solved from its canonical data "
            f"{pair(binding['canonical_clarabel'])} (target 0.5 ms), CVXPY+Clarabel {pair(binding['cvxpy_clarabel'])}; "
            f"load average {_load_at_write(data)} | `bench/bench_grip.py` |")


def ik_step() -> str:
    data = _load("ik")

    def case(row: dict) -> str:
        return f"{row['p50_ms']:.2f} / {row['p99_ms']:.2f} ms"

    collide = data["with_self_collisions"]
    return (f"| IK per step (p50 / p99) | with self-collision avoidance ({collide['collision_pairs']} capsule pairs) "
            f"{case(collide)}, holding {case(data['with_self_collisions_holding'])}, without "
            f"{case(data['without_self_collisions'])} ({data['steps']} steps of a handover-like sweep; tracking "
            f"error p99 {collide['tracking_error_p99_mm']:.2f} mm); target 0.5 ms p99; load average {_load_at_write(data)} "
            f"| `bench/bench_ik.py` |")


def messages() -> str:
    data = _load("messages")
    decode, construct = data["decode_us"], data["construct_us"]

    def us(pair: dict) -> str:
        return f"{pair['p50']:.1f} / {pair['p99']:.1f} µs"

    return (f"| decoding a `robot/state` (p50 / p99) | {us(decode['contract_typed_validated'])} validated (typed "
            f"msgspec path, its decoder built once per type), {us(decode['contract_field_by_field'])} field by field, "
            f"{us(decode['msgspec_struct_types_only'])} as an unvalidated msgspec struct; target 5 µs. Building one "
            f"(what every publisher pays per message): {us(construct['checked_in_c'])} checked in C (the same "
            f"struct), {us(construct['field_by_field'])} field by field"
            + ("" if "encode_us" not in data else f"; encoding one {us(data['encode_us']['in_c'])} packed in C, "
               f"{us(data['encode_us']['to_wire_and_packb'])} through `to_wire` and msgpack, the same bytes")
            + f"; load average {_load_at_write(data)} "
            f"| `bench/bench_messages.py` |")


def bus() -> str:
    data = _load("bus")

    def mode(name: str) -> str:
        zenoh, node = data["median"][name]["zenoh"], data["median"][name]["node"]
        stage = data["median"][name].get("stage")
        watched = "" if stage is None else (f", with the stale-input watchdog {stage['cpu_us_per_message']:.0f} µs "
                                            f"(ratio {data['ratio_cpu_stage_over_node'][name]:.2f})")
        return (f"{name}: a service's inbox to its loop {node['cpu_us_per_message']:.0f} µs{watched}, a plain Zenoh "
                f"callback with msgpack {zenoh['cpu_us_per_message']:.0f} µs (ratio "
                f"{data['ratio_cpu_node_over_zenoh'][name]:.2f}); stamp to loop {node['latency_p50_ms']:.2f} / "
                f"{node['latency_p99_ms']:.2f} ms")

    threads = data["peer_on_zenoh_default_threads"]
    compared = (f"; on Zenoh's default six threads instead of `{data['zenoh_runtime']}` (peer): inbox "
                f"{threads['median']['node']['cpu_us_per_message']:.0f} µs, plain callback "
                f"{threads['median']['zenoh']['cpu_us_per_message']:.0f} µs (ratio {data['zenoh_runtime']} / default: "
                f"{threads['ratio_cpu_configured_over_default']['node']:.2f}, "
                f"{threads['ratio_cpu_configured_over_default']['zenoh']:.2f})")
    shared = data.get("peer_zenoh_in_shared_memory")
    if shared is not None:
        runs, median = shared["runs"], shared["median"]
        compared += (f"; payloads in shared memory (peer, plain callback; {sum(r['in_shared_memory'] for r in runs)} "
                     f"of {sum(r['messages'] for r in runs)} arrived so): receiver {median['cpu_us_per_message']:.0f} µs "
                     f"(ratio to the socket {shared['ratio_receiver_cpu_shared_memory_over_socket']:.2f}), the "
                     f"source's put {median['source_put_cpu_us']:.0f} µs (ratio "
                     f"{shared['ratio_source_put_cpu_shared_memory_over_socket']:.2f}), stamp to callback "
                     f"{median['latency_p50_ms']:.2f} / {median['latency_p99_ms']:.2f} ms")
    return (f"| receiving one message, {data['rate_hz']:g} Hz through a loopback router, CPU per message (median of "
            f"{data['repeat']} runs each) | {'; '.join(mode(name) for name in data['median'])}{compared}; load average "
            f"{_loads(data['load_average']['before'][:1], data['load_average']['after'][:1])} | `bench/bench_bus.py` |")


ROWS: list[Callable[[], str | None]] = [bus, messages, hsmm_step, grip_step, ik_step, demo_hsmm, demo_baseline, demo_replay, pipeline, pipeline_mesh, pipeline_fast, pipeline_chain, pipeline_mocap_in_sim, cells,
                                 startup]


def _first_cell(row: str) -> str:
    return row.split(" | ", 1)[0]


def write(rows: list[str]) -> None:
    lines = README.read_text(encoding="utf-8").splitlines()
    anchor = next(i for i, line in enumerate(lines) if line.startswith(f"| {END_TO_END} |"))
    for row in rows:
        at = [i for i, line in enumerate(lines) if _first_cell(line) == _first_cell(row)]
        if at:
            lines[at[0]] = row
        else:
            anchor += 1
            lines.insert(anchor, row)
    README.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--write", action="store_true", help="replace the rows in README.md")
    args = parser.parse_args()
    rows = [row for render in ROWS if (row := render()) is not None]
    if args.write:
        write(rows)
    print("\n".join(rows))


if __name__ == "__main__":
    main()
