"""Locate the Franka Panda description shipped by the ``example-robot-data`` wheel.

The PyPI wheel carries no Python module, only data under its ``cmeel.prefix``; we
resolve it from the installed distribution so the model always matches the pinned
package and nothing is copied or edited by hand.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

from shared.errors import RobotModelError

_DIST = "example-robot-data"
_PANDA_REL = Path("cmeel.prefix/share/example-robot-data/robots/panda_description")


def panda_description_dir() -> Path:
    """Absolute path of ``panda_description`` inside the installed wheel.

    Raises RobotModelError naming the package and the expected folder when absent.
    """
    try:
        root = Path(str(distribution(_DIST).locate_file(_PANDA_REL))).resolve()
    except PackageNotFoundError as exc:
        raise RobotModelError(
            f"python package {_DIST!r} is not installed; install it (pinned in pyproject.toml)"
        ) from exc
    urdf = root / "urdf" / "panda.urdf"
    if not urdf.is_file():
        raise RobotModelError(f"{_DIST} is installed but {urdf} is missing")
    return root


def panda_urdf_path() -> Path:
    """Source URDF (kinematics, inertia, limits, mesh collision geometry)."""
    return panda_description_dir() / "urdf" / "panda.urdf"


def panda_primitive_collision_urdf_path() -> Path:
    """Same arm, collision made of spheres and cylinders (fast distance queries)."""
    path = panda_description_dir() / "urdf" / "panda_collision.urdf"
    if not path.is_file():
        raise RobotModelError(f"{path} is missing from {_DIST}")
    return path


def resolve_package_uri(uri: str) -> Path:
    """Map ``package://example-robot-data/robots/panda_description/...`` to a file."""
    prefix = "package://example-robot-data/robots/panda_description/"
    if not uri.startswith(prefix):
        raise RobotModelError(f"unexpected mesh uri {uri!r}; expected prefix {prefix!r}")
    path = panda_description_dir() / uri[len(prefix):]
    if not path.is_file():
        raise RobotModelError(f"mesh {path} referenced by {uri!r} does not exist")
    return path
