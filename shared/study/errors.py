"""The study toolkit's one error: a file or request is malformed; the message lists what is wrong."""

from shared.errors import HandoverError


class StudyError(HandoverError):
    """A study file or request is malformed; the message lists what is wrong."""
