"""The house's upper floor: one folder per service, and above them the entry points.

Every service package adapts a pure step from ``shared`` to the bus and exposes
``HELP`` (one line), ``add_arguments(parser)`` for its own flags and
``run(tree, args) -> int``; heavy imports happen inside ``run`` so
``handover --help`` stays fast. ``services.launch`` starts one of them
(``python -m services.<name>``), ``services.cli`` is the ``handover`` command.
Nothing in ``shared`` imports from here.
"""

import importlib
from types import ModuleType

SERVICE_NAMES = ("router", "mocap", "hsmm", "baseline", "grip", "ik", "chain", "sim", "recorder", "franka", "viewer")


def service_module(name: str) -> ModuleType:
    """The package of the service called ``name`` (one of :data:`SERVICE_NAMES`)."""
    if name not in SERVICE_NAMES:
        raise ValueError(f"unknown service {name!r}; known: {', '.join(SERVICE_NAMES)}")
    return importlib.import_module(f"services.{name}")
