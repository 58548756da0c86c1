"""How ``--set`` values and configuration files are read: YAML, with exponents read as numbers."""

from __future__ import annotations

from pathlib import Path

import pytest

from shared.config import load_config, parse_override, section
from shared.errors import ConfigError
from shared.kinematics.config import IkConfig


@pytest.mark.parametrize(("text", "value"), [
    ("1e-6", 1e-6), ("-2.5E3", -2500.0), ("+3e+2", 300.0), ("1.0e-6", 1e-6), ("0.5", 0.5), ("7", 7),
    ("1e", "1e"), ("e5", "e5"), ("[1e-3, 2]", [1e-3, 2]), ("null", None), ("peer", "peer"),
])
def test_a_set_value_is_read_as_yaml_with_exponents_as_numbers(text: str, value: object) -> None:
    assert parse_override(f"ik.x={text}") == ("ik.x", value)


def test_an_exponent_reaches_a_typed_section_from_a_flag_and_from_a_file(tmp_path: Path) -> None:
    flagged = load_config(overrides=["ik.posture_weight=1e-6"])
    assert section(flagged, "ik", IkConfig).posture_weight == 1e-6  # was the string "1e-6": refused
    file = tmp_path / "cell.yaml"
    file.write_text("ik:\n  posture_weight: 2e-5\n", encoding="utf-8")
    assert section(load_config(file), "ik", IkConfig).posture_weight == 2e-5


def test_a_set_flag_without_a_key_or_value_separator_is_refused() -> None:
    for bad in ("ik.posture_weight", "=3"):
        with pytest.raises(ConfigError, match="KEY=VALUE"):
            parse_override(bad)
