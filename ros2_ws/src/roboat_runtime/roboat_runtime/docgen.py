"""The generated blocks of docs/*.md that come from the topic contract.

A block sits between ``<!-- BEGIN name -->`` and ``<!-- END name -->``; :func:`render` rewrites
each from the data in ``roboat_runtime.contract``. The command that rewrites every generated file
(these blocks and the node types' config YAMLs) is ``python -m roboat_bringup.docgen``.
"""

from __future__ import annotations

import re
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


if __name__ == "__main__":
    raise SystemExit("the command is now: python -m roboat_bringup.docgen [--check]")
