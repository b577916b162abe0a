"""roboat: run [--repeat K] | scenarios | report DIR | compare DIR... | bench | keygen FILE | drops DIR...
(the replacement for ``ros2 launch``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from roboat_bringup.team_plan import MODES, PLANTS, RunOptions
from roboat_bringup.scenarios import DEFAULT_SCENARIO, SCENARIOS
from roboat_bringup.watchdog import DEFAULT_MAX_POSITION_ERROR_M


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="roboat", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario with the whole team, record it to MCAP, report")
    run.add_argument("--scenario", default=DEFAULT_SCENARIO, help=f"one of: {', '.join(SCENARIOS)} (default {DEFAULT_SCENARIO})")
    run.add_argument("--robots", type=int, help="team size N (with --layout, must match it)")
    run.add_argument("--layout", help="preset (series3, parallel3, canal65, single), LxW (e.g. 4x2) or squareN "
                     "(the most nearly square N modules, e.g. square17)")
    run.add_argument("--duration", type=float, dest="duration_s", help="simulated seconds (default: the scenario's)")
    run.add_argument("--seed", type=int, default=1, help="seed of every random generator (default 1)")
    run.add_argument("--mode", choices=MODES, default="lockstep", help="lockstep (reproducible) or realtime")
    run.add_argument("--noise", default="paper", help="plant noise preset: paper, none, custom (default paper)")
    run.add_argument("--environment", default="none", help="the plant's water and weather: none, calm, harbour, "
                     "canal (default none; docs/model.md, 'The environment')")
    run.add_argument("--out", type=Path, help="run directory (default runs/<time>-<scenario>-s<seed>)")
    run.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: a free one)")
    run.add_argument("--plant", choices=PLANTS, default="sim", help="'none': real drivers (or any plant) serve the contract")
    run.add_argument("--no-record", dest="record", action="store_false", help="no bag (and no report)")
    run.add_argument("--set", dest="sets", action="append", default=[], metavar="TYPE.KEY=VALUE",
                     help="a node type's own parameter, e.g. --set follower.law=fixed_gain, or a team "
                     "setting, e.g. --set team.control_rate_hz=20 (repeatable)")
    run.add_argument("--robots-per-process", type=int, help="robots hosted per process (default: 1 up to 12 robots)")
    run.add_argument("--module-params", dest="module_params_file", default="", help="module parameter YAML")
    run.add_argument("--max-error", type=float, dest="max_position_error_m", default=DEFAULT_MAX_POSITION_ERROR_M,
                     metavar="M", help="end the run (exit 1) once the structure is more than M m from its "
                     f"reference (default {DEFAULT_MAX_POSITION_ERROR_M:g}; 0 = never)")
    run.add_argument("--trajectory", dest="trajectory_file", default="", metavar="CSV",
                     help="reference of the centre of mass (header t,x,y,psi,u,v,r; from t = 0) in place of "
                          "the scenario's; the scenario still gives the layout and walls")
    run.add_argument("--fault", dest="faults", action="append", default=[], metavar="SPEC",
                     help="inject a fault (repeatable): kill:ROBOT@T, thruster:ROBOT:NAME@T, "
                     "dropout:ROBOT:imu|odom@T1-T2, nan:ROBOT@T, delay:ROBOT:MS, rogue:ROBOT@T1-T2; ROBOT is the "
                     "index (1 = r1, the leader), times simulated seconds (docs/usage.md, Faults)")
    run.add_argument("--respawn", action="store_true", help="restart a killed robot's process once it died")
    run.add_argument("--quiet", action="store_true", help="do not echo the nodes' output")
    hosts = run.add_argument_group("several hosts (docs/deployment.md)")
    hosts.add_argument("--only", action="append", default=[], metavar="PART",
                       help="run only this part of the team on this host (repeatable or a comma list): plant, "
                       "recorder, robots:I-J (1-based, r1 the leader); needs --peers, --domain-id, --key-file")
    hosts.add_argument("--peers", action="append", default=[], metavar="ADDR,...",
                       help="every host's IPv4 address, this one's included: static unicast discovery on that "
                       "interface in place of this host only")
    hosts.add_argument("--key-file", dest="key_file", default="", metavar="FILE",
                       help="the run's command key (from ./scripts/roboat keygen FILE), the same on every host")
    run.add_argument("--repeat", type=int, metavar="K", help="run seeds SEED .. SEED+K-1 one after another, "
                     "each in OUT/seed-S/, and write OUT/summary.json and summary.md (mean ± sd of every metric)")

    keygen = sub.add_parser("keygen", help="write a new run command key to FILE (mode 600) for --key-file")
    keygen.add_argument("file", type=Path)
    drops = sub.add_parser("drops", help="messages lost between hosts: the recorder's run directory, then the "
                           "other hosts' run directories of the same run")
    drops.add_argument("dirs", type=Path, nargs="+", metavar="DIR")
    sub.add_parser("scenarios", help="list the scenarios")
    rep = sub.add_parser("report", help="regenerate a recorded run's metrics.json and figures")
    rep.add_argument("dir", type=Path)
    info = sub.add_parser("info", help="what a recorded bag holds (as ros2 bag info prints it)")
    info.add_argument("dir", type=Path, metavar="DIR", help="a run directory, its bag/ or the .mcap")
    cmp_ = sub.add_parser("compare", help="recorded runs side by side: what differs, and their key metrics")
    cmp_.add_argument("dirs", type=Path, nargs="+", metavar="DIR",
                      help="run directories or repeat directories (run --repeat: mean ± sd); the first is the baseline")
    cmp_.add_argument("--keys", help="comma-separated metrics.json keys (default: the tracking, consensus and "
                      "recording figures)")
    bench = sub.add_parser("bench", help="run the benchmarks and write JSON")
    bench.add_argument("--only", action="append", help="one part (repeatable): nmpc, ekf, follower, plant, team, "
                       "seeds, robustness, scaling")
    bench.add_argument("--out", type=Path, help="write the JSON here (default: stdout)")
    bench.add_argument("--quick", action="store_true", help="fewer samples (a smoke run)")
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    if args.command == "run":
        from roboat_bringup.orchestrator import run

        fields = {k: getattr(args, k) for k in (
            "scenario", "robots", "layout", "duration_s", "seed", "mode", "noise", "environment", "out", "domain_id",
            "plant",
            "record", "robots_per_process", "module_params_file", "max_position_error_m", "trajectory_file",
            "respawn")}
        options = RunOptions(**fields, sets=tuple(args.sets), faults=tuple(args.faults), only=tuple(args.only),
                             peers=tuple(args.peers), key_file=args.key_file)
        if args.repeat is not None and args.repeat != 1:  # --repeat 1: the single run, as without it
            from roboat_bringup.repeat import run_repeats

            return run_repeats(options, args.repeat, argv, echo=sys.stdout)
        return run(options, argv=["roboat", *argv], echo=sys.stdout, quiet=args.quiet)
    if args.command == "keygen":
        from roboat_bringup.hosts import write_key_file

        try:
            write_key_file(args.file)
        except OSError as err:
            print(f"roboat keygen: cannot write {args.file}: {err.strerror or err}", file=sys.stderr)
            return 2
        print(f"roboat keygen: a new run key in {args.file} (mode 600): copy it to every host, --key-file {args.file}")
        return 0
    if args.command == "drops":
        from roboat_bringup.drops import count_drops

        dropped, detail = count_drops(*(d / "stats" for d in args.dirs))
        if dropped is None:
            print(f"roboat drops: {args.dirs[0]} has no recorder count (stats/recorder.received.json): give the "
                  "recorder's run directory first", file=sys.stderr)
            return 2
        print(json.dumps({"messages_dropped": dropped, "drops_by_topic": detail}, indent=2))
        return 0
    if args.command == "scenarios":
        for s in SCENARIOS.values():
            print(f"{s.name:10s} {s.layout:9s} {s.duration_s:6.1f} s  {s.description}")
            if s.sets:
                print(f"{'':10s} sets {' '.join(s.sets)}")
        return 0
    if args.command == "report":
        from roboat_bringup.report import make_report

        if not (args.dir / "manifest.json").exists():
            print(f"roboat report: {args.dir} is not a run directory (no manifest.json)", file=sys.stderr)
            return 2
        print(json.dumps(make_report(args.dir), indent=2))
        return 0
    if args.command == "info":
        from roboat_bringup.bag_info import format_info, read_info
        from roboat_model.errors import ConfigError

        try:
            print(format_info(read_info(args.dir)))
        except ConfigError as err:
            print(f"roboat info: {err}", file=sys.stderr)
            return 2
        return 0
    if args.command == "compare":
        from roboat_bringup.compare import DEFAULT_KEYS, compare_table, entry_label, load_entry
        from roboat_model.errors import ConfigError

        keys = tuple(k.strip() for k in args.keys.split(",") if k.strip()) if args.keys else DEFAULT_KEYS
        try:
            runs = []
            for d in args.dirs:
                manifest, metrics = load_entry(d)
                runs.append((entry_label(d, manifest), manifest, metrics))
            print(compare_table(runs, keys))
        except ConfigError as err:
            print(f"roboat compare: {err}", file=sys.stderr)
            return 2
        return 0
    if args.command == "bench":
        from roboat_testbed.bench import run_benchmarks

        run_benchmarks(args.only, args.out, quick=args.quick)
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
