"""Errors of the motion-capture sources.

They derive from :class:`shared.errors.HandoverError` so a service can catch the
project's one base type, count the fault and keep running.
"""

from __future__ import annotations

from shared.errors import HandoverError


class MocapError(HandoverError):
    """A motion-capture source cannot deliver receiver frames."""


class NatNetProtocolError(MocapError):
    """A NatNet packet is truncated, malformed or of an unsupported version."""


class NatNetConnectionError(MocapError):
    """The NatNet server did not answer the handshake or a socket cannot be opened."""
