"""The README documents the contract exactly as the code declares it."""

from pathlib import Path

from shared.contract.table import BEGIN, END, markdown_table

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_key_table_matches_the_message_declarations():
    text = README.read_text(encoding="utf-8")
    block = text[text.index(BEGIN) : text.index(END) + len(END)]
    assert block == markdown_table(), "regenerate with: python -m shared.contract.table"


def test_readme_keeps_exactly_the_two_setup_commands():
    text = README.read_text(encoding="utf-8")
    assert "make demo" in text and "make test" in text
