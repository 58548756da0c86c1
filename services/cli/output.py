"""What ``--json`` commands print: a leaf module every subcommand may import."""

from __future__ import annotations

import json
import math
from typing import Any


def json_line(value: Any) -> str:
    """Strict JSON for ``--json`` output: NaN and infinities (undefined metrics) become null."""

    def finite(item: Any) -> Any:
        if isinstance(item, float) and not math.isfinite(item):
            return None
        if isinstance(item, dict):
            return {key: finite(entry) for key, entry in item.items()}
        if isinstance(item, (list, tuple)):
            return [finite(entry) for entry in item]
        return item

    return json.dumps(finite(value), allow_nan=False, default=str)
