"""Layered configuration: file -> environment -> flags -> ``--set KEY=VALUE``.

Nothing is read at import time. Every command calls :func:`add_config_args`
on its parser and :func:`config_from_args` on the parsed namespace, then
turns the section it needs into a typed dataclass with :func:`section`, which
rejects unknown keys and lists the valid ones.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import os
import re
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

from shared.errors import ConfigError


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader reading ``1e-6`` as a number. It follows YAML 1.1, whose float
    needs a dot (``1.0e-6``), so ``--set ik.posture_weight=1e-6`` arrived as a string and the
    service refused it; YAML 1.2 and every user read it as the float."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789"))


def parse_yaml(text: str) -> Any:
    """One YAML document, with exponents without a dot read as floats (see ``_Loader``)."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass


def parse_override(override: str) -> tuple[str, Any]:
    """``KEY=VALUE`` of a ``--set`` flag: the dotted key and the value read as YAML."""
    key, separator, value = override.partition("=")
    if not separator or not key:
        raise ConfigError(f"--set expects KEY=VALUE, got {override!r}")
    return key.strip(), parse_yaml(value)


REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG_FILE = REPO_ROOT / "config" / "handover.yaml"
ENV_CONFIG = "HANDOVER_CONFIG"
ENV_CONNECT = "HANDOVER_CONNECT"
ENV_CELL = "HANDOVER_CELL"
ENV_CREDENTIALS = "HANDOVER_CREDENTIALS"

T = TypeVar("T")


def add_config_args(parser: argparse.ArgumentParser, *, networked: bool = True) -> None:
    """Add ``--config``, ``--set`` and, for networked commands, ``--connect`` and ``--cell``."""
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help=f"configuration file (default: ${ENV_CONFIG} or {DEFAULT_CONFIG_FILE.relative_to(REPO_ROOT)})",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one entry, dotted key and YAML value, e.g. --set grip.step_max_m=0.02",
    )
    if networked:
        parser.add_argument(
            "--connect",
            default=None,
            metavar="ENDPOINT",
            help=f"Zenoh router endpoint, e.g. tcp/127.0.0.1:7447 (default: ${ENV_CONNECT} or config)",
        )
        parser.add_argument(
            "--cell", default=None, help=f"robot cell name (default: ${ENV_CELL} or config)"
        )
        parser.add_argument(
            "--credentials", default=None, metavar="FILE",
            help=f"user:password file for a secured router (default: ${ENV_CREDENTIALS} or bus.credentials)",
        )


def load_config(
    path: Path | None = None,
    *,
    connect: str | None = None,
    cell: str | None = None,
    credentials: str | None = None,
    overrides: typing.Sequence[str] = (),
    environ: typing.Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """The merged configuration tree."""
    environ = os.environ if environ is None else environ
    file = path or Path(environ.get(ENV_CONFIG, DEFAULT_CONFIG_FILE))
    tree = read_yaml(file)
    tree["config_dir"] = str(file.resolve().parent)
    connect = connect or environ.get(ENV_CONNECT)
    cell = cell or environ.get(ENV_CELL)
    credentials = credentials or environ.get(ENV_CREDENTIALS)
    if connect:
        set_dotted(tree, "bus.connect", [connect])
    if cell:
        set_dotted(tree, "cell", cell)
    if credentials:
        set_dotted(tree, "bus.credentials", credentials)
    for override in overrides:
        set_dotted(tree, *parse_override(override))
    return tree


def config_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """The merged configuration for a parsed command line."""
    return load_config(
        args.config,
        connect=getattr(args, "connect", None),
        cell=getattr(args, "cell", None),
        credentials=getattr(args, "credentials", None),
        overrides=args.overrides,
    )


def read_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping, with errors that name the file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise ConfigError(f"cannot read configuration {path}: {error.strerror}") from None
    try:
        tree = parse_yaml(text) or {}
    except yaml.YAMLError as error:
        raise ConfigError(f"configuration {path} is not valid YAML: {error}") from None
    if not isinstance(tree, dict):
        raise ConfigError(f"configuration {path} must be a mapping at the top level")
    return tree


def set_dotted(tree: dict[str, Any], dotted_key: str, value: Any) -> None:
    """Set ``a.b.c`` in a nested dict, creating intermediate maps."""
    *parents, leaf = dotted_key.split(".")
    node = tree
    for part in parents:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ConfigError(f"cannot set {dotted_key}: '{part}' is not a section")
        node = child
    node[leaf] = value


def section(tree: dict[str, Any], name: str, config_type: type[T]) -> T:
    """Build the dataclass ``config_type`` from ``tree[name]`` (missing keys keep defaults)."""
    raw = tree.get(name) or {}
    if not isinstance(raw, dict):
        raise ConfigError(f"configuration section '{name}' must be a mapping")
    return build(config_type, copy.deepcopy(raw), where=name)


def build(config_type: type[T], raw: dict[str, Any], *, where: str) -> T:
    """Instantiate a (possibly nested) config dataclass from a mapping."""
    fields = {f.name: f for f in dataclasses.fields(config_type)}  # type: ignore[arg-type]
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise ConfigError(
            f"unknown key(s) {', '.join(unknown)} in '{where}'; valid: {', '.join(sorted(fields))}"
        )
    hints = typing.get_type_hints(config_type)
    values = {}
    for key, value in raw.items():
        hint = hints[key]
        if dataclasses.is_dataclass(hint) and isinstance(value, dict):
            value = build(hint, value, where=f"{where}.{key}")
        elif _is_tuple_hint(hint) and isinstance(value, list):
            value = tuple(value)
        values[key] = value
    try:
        return config_type(**values)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"invalid configuration '{where}': {error}") from None


def _is_tuple_hint(hint: Any) -> bool:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_is_tuple_hint(arg) for arg in typing.get_args(hint))
    return origin is tuple or hint is tuple
