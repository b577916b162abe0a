"""Files and limits as a user meets them: every refusal is one line and exit 2 before anything
starts (an earlier run in --out is left byte for byte), SIGTERM after the start ends a pool run
within 10 s with a bag that reads, a disk that nearly fills stops the run with what it wrote
readable, and metrics.json counts the run's rejections."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from teamkit import REPO, roboat_command, run_team
from roboat_bringup import orchestrator
from roboat_model.trajectory_io import MAX_FILE_BYTES
from roboat_runtime.domain import lease_domain

SIGTERM_BOUND_S = 10.0


def snapshot(directory: Path) -> dict[str, tuple[bytes, int]]:
    return {p.relative_to(directory).as_posix(): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(directory.rglob("*")) if p.is_file()}


@pytest.fixture
def read_only(tmp_path):
    """A directory nobody may write to: mode 0555, and for root (whom modes do not stop) immutable."""
    path = tmp_path / "ro"
    path.mkdir()
    path.chmod(0o555)
    if os.geteuid() == 0 and subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode != 0:
        path.chmod(0o755)
        pytest.skip("root without chattr: no directory it cannot write")
    yield path
    if os.geteuid() == 0:
        subprocess.run(["chattr", "-i", str(path)], capture_output=True)
    path.chmod(0o755)


def refused(*args: str) -> str:
    """``./scripts/roboat run ARGS``: exit 2, one line on stderr, no traceback, fast; the line."""
    started = time.monotonic()
    proc = roboat_command("run", "--quiet", *args, timeout_s=120)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, (args, proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr + proc.stdout
    assert time.monotonic() - started < 60.0  # no team was started
    return lines[0]


def test_refusals_are_one_line_exit_2_and_touch_nothing(tmp_path, read_only):
    earlier = tmp_path / "earlier"
    (earlier / "bag").mkdir(parents=True)
    (earlier / "metrics.json").write_text(json.dumps({"wall_s": 61.2, "rtf": 1.1}) + "\n")
    (earlier / "run_stats.json").write_text(json.dumps({"wall_s": 61.2}))
    (earlier / "bag" / "bag_0.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)))
    before = snapshot(earlier)
    assert "exists and is not empty" in refused("--out", str(earlier))
    assert snapshot(earlier) == before  # metrics.json and run_stats.json too: byte for byte

    a_file = tmp_path / "notes.txt"
    a_file.write_text("mine")
    line = refused("--out", str(a_file))
    assert line == f"roboat run: configuration error: out: {a_file} exists and is not a directory"
    assert "is not a directory" in refused("--out", str(a_file / "run"))
    assert a_file.read_text() == "mine"
    assert "cannot be written: read-only" in refused("--out", str(read_only / "run"))
    assert list(read_only.iterdir()) == []

    new = tmp_path / "new"
    with lease_domain() as held:  # another run's domain
        line = refused("--domain-id", str(held.domain_id), "--out", str(new))
    assert f"domain_id: ROS_DOMAIN_ID {held.domain_id} is in use" in line
    assert not new.exists()

    assert "robots: must be in 1..129" in refused("--robots", "1000", "--out", str(new))
    assert refused("--robots", "4", "--layout", "3x1").endswith("robots: --robots 4 but layout 3x1 has 3")
    assert "layout: 24 robots (6x4) does not fit parallel3's water" in refused("--robots", "24", "--out", str(new))
    assert "unknown scenario 'nosuch'" in refused("--scenario", "nosuch", "--out", str(new))
    big = tmp_path / "big.csv"
    with open(big, "w") as f:
        f.write("t,x,y,psi,u,v,r\n")
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: refused by its size, never read
    assert f"at most {MAX_FILE_BYTES // 1048576} MB" in refused("--trajectory", str(big), "--out", str(new))
    assert not new.exists()


def test_sigterm_after_the_start_ends_a_pool_run_within_10_s_with_a_bag_that_reads(tmp_path):
    out = tmp_path / "sigterm"
    proc = subprocess.Popen([str(REPO / "scripts" / "roboat"), "run", "--duration", "600", "--out", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO,
                            env=dict(os.environ))
    assert proc.stdout is not None
    deadline = time.monotonic() + 180
    for line in proc.stdout:  # the progress lines start with the plant
        if line.startswith("t = ") or time.monotonic() > deadline:
            break
    time.sleep(3.0)
    proc.send_signal(signal.SIGTERM)
    sent = time.monotonic()
    _stdout, stderr = proc.communicate(timeout=60)
    stop_s = time.monotonic() - sent
    assert proc.returncode == 130, stderr[-2000:]
    assert stop_s <= SIGTERM_BOUND_S, (stop_s, json.loads((out / "run_stats.json").read_text())["stop_s_by_group"])
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["abort_reason"].startswith("interrupted by SIGTERM at t = ")
    with AnyReader([out / "bag"]) as reader:
        assert sum(1 for _ in reader.messages()) == metrics["messages_recorded"] > 100


def test_a_nearly_full_disk_stops_the_run_and_what_it_wrote_reads(run_dir, monkeypatch):
    # the real check's floor cannot be reached on a real disk here: its answer is replaced once
    # the run has gone 3 s (the same code path then: abort, stop, bag, run_stats, metrics)
    first: list[float] = []

    def fills_up(path, *args, **kwargs):
        first.append(first[0] if first else time.monotonic())
        if time.monotonic() - first[0] < 3.0:
            return None
        return f"the disk of {path} is nearly full (12 MB free, below 50 MB): run stopped so that the bag and report " \
               "can still be written"

    monkeypatch.setattr(orchestrator, "low_space_reason", fills_up)
    run = run_team(run_dir, duration_s=600.0)
    assert not run.summary.ok and any("nearly full" in f for f in run.summary.failures), run.summary.failures
    assert "nearly full" in run.metrics["abort_reason"] and run.metrics["abort_reason"].endswith(" s)")
    assert json.loads((run_dir / "run_stats.json").read_text())["abort_reason"] == run.metrics["abort_reason"]
    with AnyReader([run_dir / "bag"]) as reader:
        assert sum(1 for _ in reader.messages()) == run.metrics["messages_recorded"] > 100


def test_metrics_count_the_runs_rejections_from_its_diagnostics(parallel3_run):
    m = parallel3_run.metrics
    for key in ("rejected_commands", "rejected_measurements", "watchdog_trips", "solver_failures", "late_commands"):
        assert isinstance(m[key], int) and m[key] >= 0, (key, m[key])
    assert m["rejected_commands"] == 0 and m["watchdog_trips"] == 0  # nobody else commanded the boats
    ekf = {name: n for name, n in m["rejected_by_status"].items() if "/ekf: " in name}
    assert m["rejected_measurements"] == sum(ekf.values())
    assert m["abort_reason"] is None
