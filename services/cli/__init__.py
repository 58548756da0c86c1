"""The ``handover`` command line, above the services it starts and the library it uses."""

from services.cli.app import main

__all__ = ["main"]
