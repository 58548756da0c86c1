"""One folder per service; each adapts a pure step from ``shared`` to the bus.

Every service package exposes ``HELP`` (one line), ``add_arguments(parser)``
for its own flags and ``run(tree, args) -> int``; heavy imports happen inside
``run`` so ``handover --help`` stays fast.
"""

SERVICE_NAMES = ("router", "mocap", "hsmm", "baseline", "grip", "ik", "sim", "recorder", "viewer")
