"""The README's show file reference is the one generated from the schema."""

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

from planner.show import schema
from planner.show.docs import BEGIN, END, render_reference
from planner.show.loader import schema_fields

ROOT = Path(__file__).resolve().parents[2]


def test_readme_reference_is_up_to_date():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index(BEGIN) + len(BEGIN):text.index(END)]
    assert section.strip() == render_reference().strip(), \
        "run: python tools/gen_show_docs.py"


def test_generator_check_mode_agrees():
    result = subprocess.run([sys.executable, str(ROOT / "tools" / "gen_show_docs.py"),
                             "--check"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr


def test_every_key_is_documented_with_its_unit_and_range():
    reference = render_reference()
    for path, cls in schema.SECTIONS:
        assert (f"`{path}`" if path else "top level") in reference
        for name, (_, spec, _) in schema_fields(cls).items():
            assert spec.doc, (path, name)
            row = next(line for line in reference.split(f"#### `{path}`" if path else
                                                        "#### top level")[1].splitlines()
                       if line.startswith(f"| `{name}` |"))
            if spec.unit:
                assert spec.unit in row, (path, name)
            if spec.choices:
                assert all(repr(c) in row for c in spec.choices), (path, name)


def test_every_nested_section_is_listed():
    listed = {cls for _, cls in schema.SECTIONS}
    for _, cls in schema.SECTIONS:
        for f in dataclasses.fields(cls):
            for candidate in vars(schema).values():
                if isinstance(candidate, type) and dataclasses.is_dataclass(candidate) and \
                        re.search(rf"\b{candidate.__name__}\b", str(f.type)):
                    assert candidate in listed, candidate
