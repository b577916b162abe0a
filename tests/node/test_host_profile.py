"""``ROBOAT_PROFILE_DIR``: the host process makes the profile's directory before it runs."""

from __future__ import annotations

import pytest

from roboat_bringup.ros.host import profile_file


def test_the_profile_directory_is_made_before_the_run(tmp_path):
    target = tmp_path / "not" / "yet"
    path = profile_file(str(target), "r2")
    assert target.is_dir()
    assert path == str(target / "r2.pstats")


def test_a_profile_directory_that_cannot_be_made_fails_at_once(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(OSError):
        profile_file(str(blocker / "sub"), "r2")
