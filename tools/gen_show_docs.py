"""Write the show-file reference (generated from planner.show.schema) into README.md.

    python tools/gen_show_docs.py          # rewrite the README's "Show file reference"
    python tools/gen_show_docs.py --check  # exit 1 if the README is out of date
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from planner.show.docs import replace_in  # noqa: E402


def main(argv: list[str]) -> int:
    from _readme import update

    return update(replace_in, "show file reference", "gen_show_docs.py", argv)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
