"""Rewrites every generated file from the code's data: the one command for all of them.

    python -m roboat_bringup.docgen          # rewrite what is stale
    python -m roboat_bringup.docgen --check  # exit 1 naming the stale files, change nothing

Generated are the marked blocks of docs/*.md (the topic contract's tables:
``roboat_runtime.docgen.render``) and each node type's ``config/<node>.yaml`` (its parameter
specs: ``roboat_bringup.param_yaml.render``). Files are written in the source tree, not an install
prefix; the unit tests compare the committed files with what this would write.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from roboat_bringup import param_yaml
from roboat_bringup.node_types import NODE_TYPES
from roboat_runtime import docgen as contract_docgen

ROOT = Path(__file__).resolve().parents[4]


def generated(root: Path) -> dict[Path, str]:
    """Every generated file under ``root`` and the text it should hold."""
    files = {doc: contract_docgen.render(doc.read_text()) for doc in sorted((root / "docs").glob("*.md"))}
    for node_type in NODE_TYPES.values():
        path = root / "ros2_ws" / "src" / node_type.package / "config" / node_type.yaml_file
        files[path] = param_yaml.render(node_type)
    return files


def stale(files: dict[Path, str]) -> list[Path]:
    return [path for path, text in files.items() if not path.exists() or path.read_text() != text]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roboat_bringup.docgen", description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 naming the stale files; change nothing")
    args = parser.parse_args(argv)
    files = generated(ROOT)
    old = stale(files)
    names = ", ".join(str(path.relative_to(ROOT)) for path in old)
    if args.check:
        if old:
            print(f"stale generated files (run python -m roboat_bringup.docgen): {names}")
            return 1
        return 0
    for path in old:
        path.parent.mkdir(parents=True, exist_ok=True)  # a new package's config/
        path.write_text(files[path])
    if old:
        print(f"rewrote {names}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
