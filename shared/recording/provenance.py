"""What a service ran with: its configuration tree, the model files it loaded, the build.

Every service answers Zenoh queries on ``handover/<cell>/config/<service>`` with
its provenance as JSON (a queryable: nothing is published, nothing is recorded as
traffic). The recorder asks each service it sees come alive and writes the answer
into the recording's MCAP metadata (``config/<service>``), next to its own
(``handover/recording``), so ``handover check`` rebuilds every stage with the exact
configuration it ran with, including flags such as ``hsmm --model`` and ``--set``.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shared.config import REPO_ROOT
from shared.contract import SCHEMA_VERSION
from shared.contract.keys import ROOT, check_name

CONFIG_TOPIC = "config"
RECORDING_METADATA = "handover/recording"
"""Metadata name of the recorder's own provenance."""
SERVICE_METADATA_PREFIX = "config/"
"""Metadata name prefix of each service's provenance (``config/<service>``)."""
MODEL_FILE_KEYS = ("hsmm.model",)
"""Dotted configuration keys that name a model file whose content shapes the outputs."""


def config_key(cell: str, service: str) -> str:
    """Where ``service`` of ``cell`` answers with its provenance."""
    return f"{ROOT}/{check_name('cell', cell)}/{CONFIG_TOPIC}/{check_name('service', service)}"


def resolve_file(path: str) -> Path:
    """Model paths in the configuration are relative to the repository root."""
    candidate = Path(path)
    return candidate if candidate.is_absolute() else REPO_ROOT / candidate


def sha256_of(path: Path) -> str | None:
    """Hex digest of a file's content, None when it cannot be read."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def model_files(tree: dict[str, Any]) -> dict[str, dict[str, str | None]]:
    """For each model file the tree names: its path and content hash."""
    files = {}
    for dotted in MODEL_FILE_KEYS:
        node: Any = tree
        for part in dotted.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, str):
            files[dotted] = {"path": node, "sha256": sha256_of(resolve_file(node))}
    return files


def project_version() -> dict[str, Any]:
    """The package version, the contract version and, in a git checkout, the commit."""
    try:
        package = importlib.metadata.version("handover")
    except importlib.metadata.PackageNotFoundError:
        package = "unknown"
    version: dict[str, Any] = {"package": package, "contract": SCHEMA_VERSION}
    try:
        commit = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"], capture_output=True,
                                text=True, timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5, check=True).stdout.strip()
        version.update(commit=commit, dirty=bool(dirty))
    except (OSError, subprocess.SubprocessError):
        pass  # an installed copy without git: the package version is all there is
    return version


@dataclass(frozen=True)
class Provenance:
    """One service's configuration tree, model files and build."""

    service: str
    tree: dict[str, Any]
    files: dict[str, dict[str, str | None]] = field(default_factory=dict)
    version: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, service: str, tree: dict[str, Any]) -> Provenance:
        return cls(service, tree, model_files(tree), project_version())

    def to_json(self) -> str:
        return json.dumps({"service": self.service, "tree": self.tree, "files": self.files,
                           "version": self.version}, sort_keys=True, default=str)

    @classmethod
    def from_json(cls, text: str) -> Provenance:
        """Parse what ``to_json`` wrote; ValueError (with the reason) on anything else."""
        data = json.loads(text)
        if not isinstance(data, dict) or not isinstance(data.get("tree"), dict):
            raise ValueError("provenance must be a JSON object with a 'tree' mapping")
        return cls(str(data.get("service", "")), data["tree"], data.get("files") or {}, data.get("version") or {})

    def metadata(self) -> dict[str, str]:
        """The MCAP metadata record's string map."""
        return {"json": self.to_json()}
