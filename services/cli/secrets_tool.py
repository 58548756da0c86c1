"""``handover secrets``: credentials for every identity of the secured bus, made here."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from shared.config import add_config_args, config_from_args


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    tool = subparsers.add_parser(
        "secrets", help="make (or rotate) the secured bus's credentials: one file per identity")
    tool.add_argument("--out", type=Path, default=Path("secrets"),
                      help="folder for <identity>.cred and the router's users.txt (default: secrets)")
    tool.add_argument("--rotate", nargs="*", default=None, metavar="IDENTITY",
                      help="new passwords for these identities (every one when none is named)")
    tool.add_argument("--json", action="store_true", help="one JSON object on stdout")
    add_config_args(tool, networked=False)
    tool.set_defaults(handler=secrets_command)


def secrets_command(args: argparse.Namespace) -> int:
    from services.router import RouterConfig
    from shared.bus.secrets import ensure_secrets, identities
    from shared.bus.session import BusConfig
    from shared.config import section

    tree = config_from_args(args)
    router = section(tree, "router", RouterConfig)
    access_control = Path(BusConfig.from_tree(tree).config_dir) / router.secured_zenoh_config
    users = identities(access_control)
    rotate = users if args.rotate == [] else (args.rotate or [])
    report = ensure_secrets(args.out, users, rotate)
    if args.json:
        print(json.dumps(report.as_dict()))
        return 0
    for verb, names in (("made", report.created), ("rotated", report.rotated), ("kept", report.kept)):
        if names:
            print(f"{verb}: {', '.join(names)}")
    print(f"credentials in {args.out}/ (<identity>.cred), router dictionary {args.out}/users.txt")
    if report.rotated:
        print("restart the router and the rotated identities' services to use the new passwords")
    return 0
