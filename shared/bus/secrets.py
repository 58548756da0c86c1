"""Making and rotating the secured bus's credentials on this machine (``handover secrets``).

The identities are the user names of the router's access control
(``config/zenoh/router-secured.json5``, its ``subjects``), so a lab that adds a tool
there gets credentials for it by running this again. Each identity gets a
credentials file ``<user>.cred`` (``user:password``, a random 192-bit password) and
the router gets their union as its dictionary, ``users.txt``. Existing credentials
are kept unless rotated, so running it again (``make image`` does) changes nothing.

Permissions: the folder is ``0700``, so no other user of this machine can open
anything in it; the files in it are ``0644`` so that a container's own user can read
the one file compose mounts into it (compose's file secrets keep the host's mode).
"""

from __future__ import annotations

import json
import os
import secrets
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import zenoh

from shared.bus.credentials import Credentials, read_credentials
from shared.errors import ConfigError

DICTIONARY = "users.txt"
SUFFIX = ".cred"


def identities(access_control_file: Path) -> list[str]:
    """Every user name the router's access control names, in file order."""
    try:
        subjects = zenoh.Config.from_file(str(access_control_file)).get_json("access_control/subjects")
    except zenoh.ZError as error:
        raise ConfigError(f"invalid Zenoh configuration {access_control_file}: {error}") from None
    names: list[str] = []
    for subject in json.loads(subjects) or []:
        for name in subject.get("usernames") or []:
            if name not in names:
                names.append(name)
    if not names:
        raise ConfigError(f"{access_control_file} names no user in access_control/subjects")
    return names


def credentials_file(folder: Path, user: str) -> Path:
    return Path(folder) / f"{user}{SUFFIX}"


@dataclass
class SecretsReport:
    """What one run did, per user name."""

    folder: Path
    created: list[str] = field(default_factory=list)
    rotated: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"folder": str(self.folder), "dictionary": str(self.folder / DICTIONARY),
                "created": self.created, "rotated": self.rotated, "kept": self.kept}


def ensure_secrets(folder: Path, users: Iterable[str], rotate: Iterable[str] = ()) -> SecretsReport:
    """Credentials for every user (new ones made, ``rotate`` ones replaced) and the dictionary."""
    folder = Path(folder)
    users = list(users)
    rotate = set(rotate)
    unknown = sorted(rotate - set(users))
    if unknown:
        raise ConfigError(f"cannot rotate unknown identities {', '.join(unknown)}; known: {', '.join(users)}")
    folder.mkdir(parents=True, exist_ok=True)
    folder.chmod(0o700)
    report = SecretsReport(folder)
    entries = []
    for user in users:
        path = credentials_file(folder, user)
        if path.exists() and user not in rotate:
            credentials = read_credentials(path)
            if credentials.user != user:
                raise ConfigError(f"{path} holds the identity {credentials.user!r}, not {user!r}")
            report.kept.append(user)
        else:
            (report.rotated if path.exists() else report.created).append(user)
            credentials = Credentials(user, secrets.token_urlsafe(24))
            _write(path, credentials.line() + "\n")
        entries.append(credentials.line())
    _write(folder / DICTIONARY, "\n".join(entries) + "\n")
    return report


def _write(path: Path, text: str) -> None:
    """Replace ``path`` atomically, so a router or service never reads half a file."""
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text, encoding="utf-8")
    partial.chmod(0o644)
    os.replace(partial, path)
