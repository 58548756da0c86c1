"""The viewer's side panel: the phase belief as bars, the handover in progress, the services.

Liveliness and counters come from the bus (``alive/*`` tokens, ``stats/*``); a
service that went away stays listed, marked down, so a crash is seen rather than
silently disappearing from the table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from shared.contract import PHASES

COUNTERS_SHOWN = ("received", "published", "dropped_invalid", "dropped_stale")


class StatusPanel:
    """GUI elements on a viser server, updated from contract values."""

    def __init__(self, server) -> None:
        gui = server.gui
        with gui.add_folder("Phase belief"):
            self._phase = {p: gui.add_progress_bar(0.0, color=color) for p, color in
                           zip(PHASES, ("blue", "green", "orange"))}
            self._phase_text = gui.add_markdown(self._phase_caption((0.0,) * len(PHASES), None))
        with gui.add_folder("Handover"):
            self._handover = gui.add_markdown("waiting for `event/handover_start`")
        with gui.add_folder("Services"):
            self._services = gui.add_markdown("no services seen yet")

    @staticmethod
    def _phase_caption(phase: Sequence[float], controller: str | None) -> str:
        values = " · ".join(f"{name} {value:.2f}" for name, value in zip(PHASES, phase))
        return f"{values}  \ncontroller: `{controller or '?'}`"

    def show_phase(self, phase: Sequence[float], controller: str | None) -> None:
        for name, value in zip(PHASES, phase):
            self._phase[name].value = round(100.0 * float(value), 1)
        self._phase_text.content = self._phase_caption(phase, controller)

    def show_event(self, kind: str, detail: Mapping) -> None:
        shown = ", ".join(f"{k} `{v}`" for k, v in detail.items() if k in (
            "index", "object", "controller", "trial", "outcome", "duration_s"))
        self._handover.content = f"**{kind}**: {shown}"

    def show_services(self, alive: set[str], counters: Mapping[str, Mapping[str, int]]) -> None:
        names = sorted(alive | set(counters))
        rows = ["| service | up | " + " | ".join(COUNTERS_SHOWN) + " |",
                "|---|---|" + "---|" * len(COUNTERS_SHOWN)]
        for name in names:
            values = counters.get(name, {})
            rows.append(f"| {name} | {'yes' if name in alive else '**down**'} | "
                        + " | ".join(str(values.get(c, "")) for c in COUNTERS_SHOWN) + " |")
        self._services.content = "\n".join(rows) if names else "no services seen yet"
