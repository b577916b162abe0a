"""``./scripts/roboat``: run | scenarios | report DIR | bench (the replacement for ros2 launch)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="roboat", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("run", help="run a scenario with the whole team, record it, report")
    sub.add_parser("scenarios", help="list the scenarios")
    rep = sub.add_parser("report", help="regenerate a recorded run's report")
    rep.add_argument("dir", type=Path)
    bench = sub.add_parser("bench", help="run the benchmarks and write JSON")
    bench.add_argument("--only", action="append", help="one part (repeatable): nmpc, ekf, follower, plant")
    bench.add_argument("--out", type=Path, help="write the JSON here (default: stdout)")
    bench.add_argument("--quick", action="store_true", help="fewer samples (smoke run)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "bench":
        from roboat_bringup.bench import run_benchmarks

        run_benchmarks(args.only, args.out, quick=args.quick)
        return 0
    print(f"roboat {args.command}: not implemented yet (the orchestrator issue)", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
