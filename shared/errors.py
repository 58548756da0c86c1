"""One exception tree for the whole project.

Every error that a user or a neighbouring service can provoke derives from
:class:`HandoverError`, so callers can catch one type and services can count
and drop bad input without ever dying on it.
"""

from __future__ import annotations


class HandoverError(Exception):
    """Base of every error this project raises on purpose."""


class ContractError(HandoverError):
    """A message does not satisfy the v1 message contract (bytes, type, shape, version)."""


class ConfigError(HandoverError):
    """A configuration file, flag or environment variable is invalid."""


class DatasetError(HandoverError):
    """A demonstration file or folder cannot be used (missing columns, unreadable, empty)."""


class ModelError(HandoverError):
    """A learned model file is missing, corrupt or incompatible with the requested use."""


class SolverError(HandoverError):
    """An optimisation (grip QP, IK) failed; the caller holds its last safe output."""


class RobotModelError(HandoverError):
    """The robot description cannot be built or lacks a requested frame or joint."""
