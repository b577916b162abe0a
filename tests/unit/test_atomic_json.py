"""JSON files of a run are written whole or not at all: a full disk leaves the old file (or none),
never a truncated one, and no temporary file behind."""

from __future__ import annotations

import builtins
import errno
import json

import pytest

from roboat_runtime import run_stats
from roboat_runtime.run_stats import write_json_atomic, write_stats


class FullDisk:
    """An open() whose files take ``room`` bytes, then raise ENOSPC (as a full disk does)."""

    def __init__(self, room: int) -> None:
        self.room = room
        self.real_open = builtins.open

    def __call__(self, path, mode="r", *args, **kwargs):
        f = self.real_open(path, mode, *args, **kwargs)
        if "w" not in mode:
            return f
        room, real_write = self.room, f.write

        def write(text):
            nonlocal room
            if len(text) > room:
                real_write(text[:room])
                f.flush()
                raise OSError(errno.ENOSPC, "No space left on device")
            room -= len(text)
            return real_write(text)

        f.write = write
        return f


def test_a_write_replaces_the_file_whole(tmp_path):
    path = tmp_path / "metrics.json"
    write_json_atomic(path, {"a": 1})
    write_json_atomic(path, {"a": 2, "b": [1.5, None]})
    assert json.loads(path.read_text()) == {"a": 2, "b": [1.5, None]}
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]


@pytest.mark.parametrize("room", [0, 5])
def test_a_full_disk_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch, room):
    path = tmp_path / "run_stats.json"
    write_json_atomic(path, {"wall_s": 61.2})
    before = path.read_bytes()
    monkeypatch.setattr(builtins, "open", FullDisk(room))
    with pytest.raises(OSError) as err:
        write_json_atomic(path, {"wall_s": 0.0, "rtf": 6.5e10, "padding": "x" * 100})
    assert err.value.errno == errno.ENOSPC
    monkeypatch.undo()
    assert path.read_bytes() == before  # the complete old file
    assert [p.name for p in tmp_path.iterdir()] == ["run_stats.json"]


def test_a_full_disk_on_a_first_write_leaves_no_file(tmp_path, monkeypatch):
    monkeypatch.setattr(builtins, "open", FullDisk(3))
    with pytest.raises(OSError):
        write_json_atomic(tmp_path / "metrics.json", {"x": 1})
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []  # absent, never 0 bytes or truncated


def test_a_value_json_cannot_hold_writes_nothing(tmp_path):
    with pytest.raises(TypeError):
        write_json_atomic(tmp_path / "m.json", {"x": object()})
    assert list(tmp_path.iterdir()) == []


def test_node_stats_go_through_the_same_writer(tmp_path, monkeypatch):
    monkeypatch.setenv(run_stats.STATS_DIR_ENV, str(tmp_path / "stats"))
    path = write_stats("r1.published", {"/r1/wrench": 3})
    assert json.loads(path.read_text()) == {"/r1/wrench": 3}
    assert [p.name for p in (tmp_path / "stats").iterdir()] == ["r1.published.json"]


def test_a_value_json_does_not_know_is_written_with_the_default_given(tmp_path):
    path = write_json_atomic(tmp_path / "manifest.json", {"path": tmp_path}, default=str)
    assert json.loads(path.read_text()) == {"path": str(tmp_path)}
