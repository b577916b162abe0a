"""Regenerates the generated blocks of docs/*.md from the code's data.

    python -m roboat_runtime.docgen          # rewrite the blocks in place
    python -m roboat_runtime.docgen --check  # exit 1 if a block is stale (the tests do this)
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Callable

from roboat_runtime import contract

BLOCKS: dict[str, Callable[[], str]] = {
    "topics": contract.markdown_table,
    "topic-fields": contract.markdown_units,
}


def render(text: str, blocks: dict[str, Callable[[], str]] = BLOCKS) -> str:
    for name, make in blocks.items():
        pattern = re.compile(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", re.S)
        text = pattern.sub(lambda m: m.group(1) + make() + "\n" + m.group(2), text)
    return text


def main(argv: list[str]) -> int:
    root = Path(__file__).resolve().parents[4]
    stale = []
    for doc in sorted((root / "docs").glob("*.md")):
        old = doc.read_text()
        new = render(old)
        if new != old:
            stale.append(doc)
            if "--check" not in argv:
                doc.write_text(new)
    if stale and "--check" in argv:
        print("stale generated blocks in: " + ", ".join(str(s) for s in stale))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
