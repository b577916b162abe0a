"""``./scripts/roboat run ... --repeat K``: the same run for seeds seed ... seed+K-1, with statistics.

The paper ran each experiment 5 times; this runs the seeds one after another (the machine is
small), each exactly as ``run --seed S --out OUT/seed-S`` would (a child ``roboat run`` process: its
own domain lease, start-up timing, memory and signals, so a seed of a repeat is the single run of
that seed), and writes

* ``OUT/summary.json``: for every numeric metric of the seeds' ``metrics.json`` (nested ones
  flattened as ``key.sub``) the number of values, mean, sample standard deviation (n - 1 in the
  denominator; null below 2 values), min, max and the value of each seed; every seed's status;
  rewritten after each seed, so an interrupted repeat keeps what it ran;
* ``OUT/summary.md``: the table of mean ± sd of the top-level metrics, one column per seed.

A seed that failed (non-zero exit, or no ``metrics.json``) or was interrupted is listed with why
and left out of the statistics (the summary says so); the repeat's exit code is then non-zero.

Entry points: ``check_repeat`` and ``preflight`` (refusals before anything starts), ``aggregate`` and
``summary_markdown`` (pure), ``child_argv``, ``run_repeats`` (the loop).
"""

from __future__ import annotations

import json
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from datetime import datetime
from pathlib import Path
from typing import IO, Any, Callable

from roboat_bringup.compare import mean_sd_text, number_text
from roboat_bringup.progress import clock_text
from roboat_model.errors import ConfigError

SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"
# the plant's seed is a ROS integer parameter (int64)
MAX_SEED = 2**63 - 1
# numbers of metrics.json that say what ran, not how it went
IDENTITY_KEYS = frozenset({"seed", "robots"})
SD_DEFINITION = "sample standard deviation (n - 1 in the denominator); null with fewer than 2 values"
EXCLUDED = "failed and interrupted seeds are listed in runs and left out of every statistic"
INTERRUPTED_EXIT = 130


def seed_dir_name(seed: int) -> str:
    return f"seed-{seed}"


@dataclass(frozen=True)
class SeedRun:
    """One seed of a repeat: how it ended and, if it reported, its metrics."""

    seed: int
    exit_code: int
    metrics: dict[str, Any] | None
    wall_s: float = 0.0  # the child command's wall time, start-up and report included

    @property
    def status(self) -> str:
        if self.exit_code == INTERRUPTED_EXIT:
            return "interrupted"
        return "ok" if self.exit_code == 0 and self.metrics is not None else "failed"

    @property
    def reason(self) -> str | None:
        if self.status == "ok":
            return None
        why = (self.metrics or {}).get("abort_reason")
        if why:
            return str(why)
        return f"exit code {self.exit_code}" + ("" if self.metrics is not None else ", no metrics.json")


def check_repeat(seed: int, repeat: int) -> None:
    """ConfigError("repeat", why) unless seeds seed .. seed+repeat-1 can all be run."""
    if repeat < 1:
        raise ConfigError("repeat", f"must be at least 1, got {repeat}")
    if seed < 0:
        raise ConfigError("seed", f"must be >= 0, got {seed}")
    if seed + repeat - 1 > MAX_SEED:
        raise ConfigError("repeat", f"seeds {seed} .. {seed + repeat - 1} pass the largest seed, {MAX_SEED} "
                          "(a ROS integer parameter)")


def numeric_metrics(metrics: dict[str, Any], prefix: str = "") -> dict[str, float | None]:
    """Every number of ``metrics`` (nested dicts as 'key.sub'; not booleans, not IDENTITY_KEYS);
    a null or non-finite value is None (no value), so a key null in one seed is still a key."""
    flat: dict[str, float | None] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if not prefix and key in IDENTITY_KEYS:
            continue
        if isinstance(value, dict):
            flat.update(numeric_metrics(value, name + "."))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            flat[name] = float(value) if math.isfinite(value) else None
        elif value is None:
            flat[name] = None
    return flat


def statistic(values: list[float]) -> dict[str, float | int | None]:
    return {"n": len(values), "mean": statistics.fmean(values) if values else None,
            "sd": statistics.stdev(values) if len(values) > 1 else None,
            "min": min(values, default=None), "max": max(values, default=None)}


def aggregate(runs: list[SeedRun], seeds: list[int], argv: list[str] | None = None,
              scenario: str | None = None) -> dict[str, Any]:
    """summary.json's content: the statistics of the seeds that ran ok, and every seed's status
    (``seeds`` all those asked for; one not in ``runs`` has not run yet)."""
    ok = [r for r in runs if r.status == "ok"]
    flat = {r.seed: numeric_metrics(r.metrics or {}) for r in ok}
    keys = list(dict.fromkeys(k for r in ok for k in flat[r.seed]))
    table: dict[str, Any] = {}
    for key in keys:
        by_seed = {r.seed: flat[r.seed].get(key) for r in ok}
        values = [v for v in by_seed.values() if v is not None]
        if values:  # a key no seed has a number for (e.g. a null clearance without walls) says nothing
            table[key] = statistic(values) | {"by_seed": {str(s): v for s, v in by_seed.items()}}
    return {
        "scenario": scenario or next((r.metrics.get("scenario") for r in runs if r.metrics), None),
        "argv": list(argv or []),
        "seeds": list(seeds),
        "seeds_ok": [r.seed for r in ok],
        "seeds_failed": [r.seed for r in runs if r.status != "ok"],
        "complete": len(runs) == len(seeds) and all(r.status != "interrupted" for r in runs),
        "sd": SD_DEFINITION,
        "excluded": EXCLUDED,
        "runs": [{"seed": r.seed, "dir": seed_dir_name(r.seed), "status": r.status, "exit_code": r.exit_code,
                  "reason": r.reason, "command_wall_s": round(r.wall_s, 1)} for r in runs],
        "metrics": table,
    }


def summary_markdown(summary: dict[str, Any]) -> str:
    """The table of mean ± sd of the top-level metrics (the nested ones: summary.json), a column
    per seed; the failed seeds listed under it."""
    ok = summary["seeds_ok"]
    lines = [f"# {summary.get('scenario') or 'run'}: seeds {', '.join(map(str, summary['seeds']))}", "",
             f"mean ± sd over the {len(ok)} seeds that ran ok; sd: {summary['sd']}. "
             f"Nested metrics (by phase, by topic): {SUMMARY_JSON}.", "",
             "| " + " | ".join(["metric", "mean ± sd", "n", *(f"seed {s}" for s in ok)]) + " |",
             "|" + "---|" * (3 + len(ok))]
    for key, stat in summary["metrics"].items():
        if "." in key:
            continue
        cells = [key, mean_sd_text(stat["mean"], stat["sd"]), str(stat["n"]), *(number_text(stat["by_seed"].get(str(s))) for s in ok)]
        lines.append("| " + " | ".join(cells) + " |")
    failed = [r for r in summary["runs"] if r["status"] != "ok"]
    if failed:
        lines += ["", "Left out of the statistics:", ""]
        lines += [f"* seed {r['seed']} {r['status']}: {r['reason']} ({r['dir']}/)" for r in failed]
    not_run = [s for s in summary["seeds"] if s not in {r["seed"] for r in summary["runs"]}]
    if not_run:
        lines += ["", f"Not run (the repeat was stopped): seeds {', '.join(map(str, not_run))}."]
    return "\n".join(lines) + "\n"


# -- the command line of each seed ------------------------------------------------------------
_REPLACED = ("--repeat", "--seed", "--out")


def _replaced_option(token: str) -> bool:
    """``token`` names one of _REPLACED, in full or as the prefix argparse took for it (argv
    has parsed, so a prefix it holds is unambiguous)."""
    name = token.split("=", 1)[0]
    return token.startswith("--") and len(name) >= 3 and any(full.startswith(name) for full in _REPLACED)


def child_argv(argv: list[str], seed: int, run_dir: Path) -> list[str]:
    """``run ...`` as the user typed it, without --repeat, --seed and --out (and their values),
    plus ``--seed SEED --out RUN_DIR``: the single run of that seed."""
    kept: list[str] = []
    skip = False
    for token in argv:
        if skip:
            skip = False
        elif _replaced_option(token):
            skip = "=" not in token
        else:
            kept.append(token)
    return [*kept, "--seed", str(seed), "--out", str(run_dir)]


def default_repeat_dir(repo_root: Path, scenario: str, seed: int, repeat: int) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return repo_root / "runs" / f"{stamp}-{scenario}-s{seed}-x{repeat}"


# -- the loop ---------------------------------------------------------------------------------
def preflight(options: Any, repeat: int, out: Path) -> list[int]:
    """The refusals of a repeat, before anything starts (nothing written): the seeds, the
    directory, and the configuration of its first and last seed as the orchestrator plans them."""
    from roboat_bringup.orchestrator import Team
    from roboat_bringup.preflight import check_domain_id, check_out_dir

    check_repeat(options.seed, repeat)
    if not options.record:
        raise ConfigError("repeat", "needs each seed's metrics.json: drop --no-record")
    check_out_dir(out)
    check_domain_id(options.domain_id)
    seeds = list(range(options.seed, options.seed + repeat))
    for seed in sorted({seeds[0], seeds[-1]}):
        Team(replace(options, seed=seed, out=out / seed_dir_name(seed)), echo=None)  # ConfigError, writes nothing
    return seeds


def write_summary(out: Path, summary: dict[str, Any]) -> None:
    from roboat_runtime.run_stats import write_json_atomic

    write_json_atomic(out / SUMMARY_JSON, summary)
    tmp = out / (SUMMARY_MD + ".tmp")
    tmp.write_text(summary_markdown(summary))
    tmp.replace(out / SUMMARY_MD)


def _read_metrics(run_dir: Path) -> dict[str, Any] | None:
    try:
        return json.loads((run_dir / "metrics.json").read_text())
    except (OSError, ValueError):
        return None


def run_child(command: list[str], env: dict[str, str], preexec: Callable[[], None] | None) -> int:
    """Run one seed's ``roboat run``; a SIGINT or SIGTERM that reaches us is passed on to it (it
    stops its team cleanly and finalises the bag, then exits 130) and waited for."""
    proc = subprocess.Popen(command, env=env, preexec_fn=preexec)
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def forward(signum: int, _frame: object) -> None:
        if proc.poll() is None:
            proc.send_signal(signum)  # the orchestrator's handler is idempotent: a terminal's Ctrl-C reached it too

    for sig in previous:
        signal.signal(sig, forward)
    try:
        return proc.wait()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run_repeats(options: Any, repeat: int, argv: list[str], echo: IO[str] = sys.stdout) -> int:
    """The loop: 0 if every seed ran ok, 1 if one failed, 130 if interrupted, 2 refused."""
    from roboat_bringup.orchestrator import LOCAL_DDS_ENV, REPO_ROOT, _die_with_parent
    from roboat_bringup.preflight import create_out_dir

    out = Path(options.out or default_repeat_dir(REPO_ROOT, options.scenario, options.seed, repeat)).resolve()
    try:
        seeds = preflight(options, repeat, out)
        create_out_dir(out)
    except ConfigError as err:
        print(f"roboat run: configuration error: {err}", file=sys.stderr)
        return 2
    env = dict(os.environ) | LOCAL_DDS_ENV  # the children lease their own ROS_DOMAIN_ID
    runs: list[SeedRun] = []
    summary = aggregate(runs, seeds, ["roboat", *argv], options.scenario)
    started = time.monotonic()
    for i, seed in enumerate(seeds):
        eta = ""
        if runs:
            per_seed = (time.monotonic() - started) / len(runs)
            eta = f"; the repeat's ETA {clock_text(per_seed * (len(seeds) - i))}"
        run_dir = out / seed_dir_name(seed)
        print(f"roboat run: repeat {i + 1}/{len(seeds)}: seed {seed} -> {run_dir}{eta}", file=echo, flush=True)
        t0 = time.monotonic()
        code = run_child([sys.executable, "-m", "roboat_bringup.cli", *child_argv(argv, seed, run_dir)], env,
                         _die_with_parent)
        runs.append(SeedRun(seed, code, _read_metrics(run_dir), time.monotonic() - t0))
        summary = aggregate(runs, seeds, ["roboat", *argv], options.scenario)
        write_summary(out, summary)
        if code == INTERRUPTED_EXIT:
            break
    print_repeat_summary(summary, out, echo)
    if any(r.status == "interrupted" for r in runs):
        return INTERRUPTED_EXIT
    return 0 if all(r.status == "ok" for r in runs) else 1


SHOWN_KEYS = ("position_rms_m", "heading_rms_deg", "max_position_error_m", "consensus_force_rel_error",
              "consensus_torque_rel_error", "min_wall_clearance_m", "messages_dropped")


def print_repeat_summary(summary: dict[str, Any], out: Path, echo: IO[str]) -> None:
    for r in summary["runs"]:
        if r["status"] != "ok":
            what = "FAILED seed" if r["status"] == "failed" else "seed"
            print(f"roboat run: {what} {r['seed']} {r['status']}: {r['reason']} (left out of the statistics)",
                  file=sys.stderr)
    stats = summary["metrics"]
    shown = ", ".join(f"{k} {mean_sd_text(stats[k]['mean'], stats[k]['sd'])}" for k in SHOWN_KEYS if k in stats)
    print(f"roboat run: {len(summary['seeds_ok'])}/{len(summary['seeds'])} seeds ok; "
          + (f"mean ± sd (sample): {shown}" if shown else "no statistics"), file=echo)
    print(f"roboat run: results in {out} ({SUMMARY_MD}, {SUMMARY_JSON}, {seed_dir_name(summary['seeds'][0])}/ ...)",
          file=echo)
