"""Write the show-file reference (generated from planner.show.schema) into README.md.

    python tools/gen_show_docs.py          # rewrite the README's "Show file reference"
    python tools/gen_show_docs.py --check  # exit 1 if the README is out of date
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.show.docs import replace_in  # noqa: E402


def main(argv: list[str]) -> int:
    readme = ROOT / "README.md"
    text = readme.read_text(encoding="utf-8")
    new = replace_in(text)
    if "--check" in argv:
        if new != text:
            print("README.md's show file reference is out of date: run "
                  "python tools/gen_show_docs.py")
            return 1
        print("README.md's show file reference is up to date")
        return 0
    if new != text:
        tmp = readme.with_suffix(".md.tmp")
        tmp.write_text(new, encoding="utf-8")
        tmp.replace(readme)
        print("updated README.md's show file reference")
    else:
        print("README.md's show file reference was up to date")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
