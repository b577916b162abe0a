"""Leftover Fast DDS shared-memory files: removed when no live process holds their lock."""

from __future__ import annotations

import fcntl
import os
import time
from pathlib import Path

from roboat_bringup.shm_segments import remove_leftovers

OLD = time.time() - 60.0


def _segment(d: Path, name: str, size: int = 1000, age_from: float = OLD) -> Path:
    (d / name).write_bytes(b"\0" * size)
    lock = d / f"{name}_el"
    lock.write_bytes(b"")
    os.utime(lock, (age_from, age_from))
    return lock


def test_a_segment_nobody_holds_is_removed_with_its_lock(tmp_path: Path) -> None:
    _segment(tmp_path, "fastrtps_0123456789abcdef", size=4096)
    assert remove_leftovers(tmp_path) == (1, 4096)
    assert os.listdir(tmp_path) == []


def test_a_held_or_young_segment_and_other_files_are_kept(tmp_path: Path) -> None:
    held = _segment(tmp_path, "fastrtps_aaaaaaaaaaaaaaaa")
    _segment(tmp_path, "fastrtps_bbbbbbbbbbbbbbbb", age_from=time.time())
    (tmp_path / "fastrtps_port7411").write_bytes(b"x")  # a port without a lock file: not ours to judge
    (tmp_path / "lttng-ust-wait-6").write_bytes(b"")
    before = sorted(os.listdir(tmp_path))
    with open(held, "ab") as owner:  # a live owner: the exclusive flock of its process
        fcntl.flock(owner, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert remove_leftovers(tmp_path) == (0, 0)
    assert sorted(os.listdir(tmp_path)) == before
    # the owner gone, its segment goes; the young one stays until it is old enough
    assert remove_leftovers(tmp_path)[0] == 1
    assert "fastrtps_aaaaaaaaaaaaaaaa" not in os.listdir(tmp_path)
    assert "fastrtps_bbbbbbbbbbbbbbbb" in os.listdir(tmp_path)


def test_a_port_goes_with_its_mutex(tmp_path: Path) -> None:
    _segment(tmp_path, "fastrtps_port7413", size=500)
    (tmp_path / "sem.fastrtps_port7413_mutex").write_bytes(b"\0" * 32)
    assert remove_leftovers(tmp_path) == (1, 532)
    assert os.listdir(tmp_path) == []


def test_a_missing_directory_removes_nothing(tmp_path: Path) -> None:
    assert remove_leftovers(tmp_path / "none") == (0, 0)
