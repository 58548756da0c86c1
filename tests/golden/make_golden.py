"""Regenerate the golden recordings: one short demo handover per controller, recorded.

    .venv/bin/python tests/golden/make_golden.py [--only NAME]

Run it on purpose, after a deliberate change to what hsmm, baseline, grip or ik
compute (``handover check`` of the old goldens then fails and says where): each
golden is a real ``handover demo`` run with its recording cut after the first
``event/handover_end`` and without the services' stats, so the files stay small.
Commit the new files with the change that made them necessary.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from shared.recording import McapLog  # noqa: E402
from shared.recording.reading import load_recording  # noqa: E402

GOLDEN_DIR = Path(__file__).resolve().parent
GOLDENS = {
    "hsmm-clothes": ["--controller", "hsmm", "--objects", "clothes", "--receiver-height", "1.75"],
    "baseline-book": ["--controller", "baseline", "--objects", "book", "--receiver-height", "1.65"],
}


def trim(source: Path, target: Path) -> int:
    """Copy ``source`` to ``target``: its metadata, then every sample but the stats from the first
    handover start (before it the receiver waits for a robot that is not up yet) up to and
    including the first handover end. Returns the number of samples kept."""
    recording = load_recording(source)
    log = McapLog(target)
    kept, started = 0, False
    try:
        for name, metadata in recording.metadata.items():
            log.write_metadata(name, metadata)
        for sample in recording.samples:
            started = started or sample.key.endswith("/event/handover_start")
            if not started or "/stats/" in sample.key:
                continue
            log.write(sample)
            kept += 1
            if sample.key.endswith("/event/handover_end"):
                break
    finally:
        log.close()
    return kept


def make(name: str, out_dir: Path) -> Path:
    with tempfile.TemporaryDirectory() as scratch:
        raw = Path(scratch) / "raw.mcap"
        command = [sys.executable, "-m", "services.cli", "demo", "--handovers", "1", *GOLDENS[name],
                   "--record", str(raw), "--out", str(Path(scratch) / "run"), "--json"]
        subprocess.run(command, cwd=REPO, check=True, stdout=subprocess.DEVNULL)
        target = out_dir / f"{name}.mcap"
        kept = trim(raw, target)
    print(f"{target}: {kept} messages, {target.stat().st_size / 1024:.0f} KiB")
    return target


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(GOLDENS), default=None, help="regenerate one golden")
    parser.add_argument("--out", type=Path, default=GOLDEN_DIR, help="folder to write to (default: here)")
    args = parser.parse_args(argv)
    for name in [args.only] if args.only else GOLDENS:
        make(name, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
