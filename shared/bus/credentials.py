"""Who a session is on a secured bus: a Zenoh user name and password from a file.

A secured router (``handover run router --users FILE``) admits only sessions that
log in with a user name and password from its dictionary, and its access control
(``config/zenoh/router-secured.json5``) decides per user name what that session may
publish. Each service reads its own credentials file, one ``user:password`` line
(the format of the router's dictionary, made by ``handover secrets``), from
``bus.credentials``, ``$HANDOVER_CREDENTIALS`` or ``--credentials FILE``. A file
rather than a flag, so the password shows up in no process listing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import zenoh

from shared.errors import ConfigError

SEPARATOR = ":"


@dataclass(frozen=True)
class Credentials:
    """One identity on the bus. ``repr`` hides the password (it ends up in logs)."""

    user: str
    password: str

    def __repr__(self) -> str:
        return f"Credentials(user={self.user!r})"

    def line(self) -> str:
        """The ``user:password`` line of a credentials file and of the router's dictionary."""
        return f"{self.user}{SEPARATOR}{self.password}"

    def apply(self, config: zenoh.Config) -> None:
        """Log in with these credentials when ``config`` opens a session."""
        config.insert_json5(
            "transport/auth/usrpwd", json.dumps({"user": self.user, "password": self.password})
        )


def parse_line(text: str, *, where: str) -> Credentials:
    """``user:password`` (surrounding whitespace ignored) or a ConfigError naming ``where``."""
    user, separator, password = text.strip().partition(SEPARATOR)
    if not separator or not user or not password or any(c.isspace() for c in user + password):
        raise ConfigError(f"{where}: expected one line 'user:password' without spaces")
    return Credentials(user, password)


def read_credentials(path: str | Path) -> Credentials:
    """The identity in a credentials file, with errors that name the file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise ConfigError(
            f"cannot read credentials {path}: {error.strerror} (make them with `handover secrets`)"
        ) from None
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if len(lines) != 1:
        raise ConfigError(f"credentials {path}: expected exactly one line 'user:password'")
    return parse_line(lines[0], where=f"credentials {path}")
