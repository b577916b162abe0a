"""The run directory, domain and disk checks made before a run starts, and while it runs."""

from __future__ import annotations

import errno
import os
import subprocess
from pathlib import Path

import pytest

from roboat_bringup.preflight import (MB, MIN_FREE_RUN_MB, MIN_FREE_START_MB, RESERVE_FILE, DiskReserve,
                                      check_domain_id, check_out_dir, create_out_dir, low_space_reason)
from roboat_model.errors import ConfigError


def read_only_dir(path: Path) -> Path:
    """A directory nobody may write to: mode 0555, and for root (whom modes do not stop) immutable."""
    path.mkdir()
    path.chmod(0o555)
    if os.geteuid() == 0 and subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode != 0:
        path.chmod(0o755)
        pytest.skip("root without chattr: no directory it cannot write")
    return path


@pytest.fixture
def read_only(tmp_path):
    path = read_only_dir(tmp_path / "ro")
    yield path
    if os.geteuid() == 0:
        subprocess.run(["chattr", "-i", str(path)], capture_output=True)
    path.chmod(0o755)


def refused(path: Path, **kwargs) -> str:
    with pytest.raises(ConfigError) as err:
        check_out_dir(path, **kwargs)
    assert err.value.field == "out"
    return str(err.value)


def test_a_new_or_empty_directory_is_accepted(tmp_path):
    check_out_dir(tmp_path / "a" / "b" / "run")  # parents to create
    (tmp_path / "empty").mkdir()
    check_out_dir(tmp_path / "empty")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]  # the check created nothing
    assert list((tmp_path / "empty").iterdir()) == []


def test_an_earlier_run_is_refused_and_left_byte_for_byte(tmp_path):
    run = tmp_path / "run"
    (run / "bag").mkdir(parents=True)
    files = {run / "metrics.json": b'{"wall_s": 61.2}\n', run / "run_stats.json": b'{"rtf": 1.1}',
             run / "bag" / "bag_0.mcap": bytes(range(256))}
    for path, data in files.items():
        path.write_bytes(data)
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in files}
    assert "exists and is not empty" in refused(run)
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in files} == before
    assert sorted(p.relative_to(run).as_posix() for p in run.rglob("*")) == ["bag", "bag/bag_0.mcap", "metrics.json",
                                                                           "run_stats.json"]


def test_a_file_or_a_path_through_a_file_is_refused(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("x")
    assert "exists and is not a directory" in refused(f)
    assert f"{f} is not a directory" in refused(f / "run")
    assert f.read_text() == "x"


def test_a_read_only_directory_is_refused(read_only):
    assert "cannot be written: read-only" in refused(read_only / "run")
    assert "read-only" in refused(read_only)
    with pytest.raises(ConfigError, match="^out: .* cannot be created"):
        create_out_dir(read_only / "run")


def test_a_file_system_without_room_for_a_run_is_refused(tmp_path):
    message = refused(tmp_path / "run", free=lambda _p: (MIN_FREE_START_MB - 1) * MB)
    assert f"only {MIN_FREE_START_MB - 1:.0f} MB free" in message and f"needs {MIN_FREE_START_MB:.0f} MB" in message
    check_out_dir(tmp_path / "run", free=lambda _p: MIN_FREE_START_MB * MB)


def test_domain_ids_beyond_ros_range_are_refused():
    for ok in (None, 0, 1, 232):
        check_domain_id(ok)
    for bad in (-1, 233, 1000):
        with pytest.raises(ConfigError, match="^domain_id: must be in 0..232"):
            check_domain_id(bad)


def test_low_space_stops_a_run_below_its_floor_only(tmp_path):
    assert low_space_reason(tmp_path, free=lambda _p: MIN_FREE_RUN_MB * MB) is None
    reason = low_space_reason(tmp_path, free=lambda _p: 3 * MB)
    assert reason.startswith(f"the disk of {tmp_path} is nearly full (3 MB free, below {MIN_FREE_RUN_MB:.0f} MB)")

    def gone(_p):
        raise FileNotFoundError(2, "No such file or directory")

    assert low_space_reason(tmp_path / "gone", free=gone) is None
    assert low_space_reason(tmp_path) is None  # this machine's real disk has room


def test_the_disk_reserve_holds_its_room_until_released(tmp_path):
    reserve = DiskReserve(tmp_path, mb=2.0)
    assert reserve.path.parent == tmp_path and reserve.path.name == RESERVE_FILE
    assert reserve.path.stat().st_blocks * 512 >= 2 * MB  # allocated, not a sparse file
    reserve.release()
    reserve.release()  # safe twice
    assert list(tmp_path.iterdir()) == []


def test_a_reserve_the_disk_cannot_hold_is_a_config_error_leaving_nothing(tmp_path, monkeypatch):
    def full(fd, offset, length):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "posix_fallocate", full)
    with pytest.raises(ConfigError, match=r"^out: .*cannot reserve 20 MB .*No space left on device"):
        DiskReserve(tmp_path)
    assert list(tmp_path.iterdir()) == []
