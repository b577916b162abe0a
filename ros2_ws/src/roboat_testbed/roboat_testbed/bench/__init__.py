"""``./scripts/roboat bench``: every part's benchmark, one JSON document.

A part is a function ``run(quick: bool) -> dict[str, ...]`` returning keys prefixed with the
part's name (``"nmpc.median_ms"``; ``"robustness"``: a list of table rows); a part that draws a
figure also takes ``out``, the JSON's path, and writes its PNG beside it. Benchmarks measure;
tests never time.
"""

from __future__ import annotations

import importlib
import inspect
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

# part name -> "module:function"
PARTS: dict[str, str] = {
    "nmpc": "roboat_testbed.bench.nmpc:run",
    "ekf": "roboat_testbed.bench.ekf:run",
    "follower": "roboat_testbed.bench.follower:run",
    "plant": "roboat_testbed.bench.plant:run",
    "team": "roboat_testbed.bench.team:run",
    "seeds": "roboat_testbed.bench.seeds:run",
    "robustness": "roboat_testbed.bench.robustness:run",
    "scaling": "roboat_testbed.bench.scaling:run",
}


def available_parts() -> list[str]:
    parts = []
    for name, target in PARTS.items():
        module = target.split(":")[0]
        try:
            importlib.util.find_spec(module)  # type: ignore[attr-defined]
        except ModuleNotFoundError:
            continue
        if importlib.util.find_spec(module) is not None:  # type: ignore[attr-defined]
            parts.append(name)
    return parts


def run_benchmarks(only: list[str] | None, out: Path | None, quick: bool = False) -> dict[str, Any]:
    names = only or available_parts()
    unknown = [n for n in names if n not in PARTS]
    if unknown:
        raise SystemExit(f"bench: unknown part {unknown[0]!r} (parts: {', '.join(PARTS)})")
    result: dict[str, Any] = {
        "meta.python": platform.python_version(),
        "meta.machine": platform.machine(),
        "meta.started_unix_s": time.time(),
    }
    for name in names:
        module_name, func = PARTS[name].split(":")
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as err:
            raise SystemExit(f"bench: part {name!r} is not available ({err})") from None
        print(f"bench: {name} ...", file=sys.stderr, flush=True)
        started = time.monotonic()
        part = getattr(module, func)
        # a part that draws a figure takes the JSON's path and writes its PNG beside it
        extra = {"out": out} if "out" in inspect.signature(part).parameters else {}
        result.update(part(quick=quick, **extra))
        result[f"{name}.bench_wall_s"] = round(time.monotonic() - started, 3)
    text = json.dumps(result, indent=2, sort_keys=True)
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text + "\n")
        print(f"bench: wrote {out}", file=sys.stderr)
    else:
        print(text)
    return result
