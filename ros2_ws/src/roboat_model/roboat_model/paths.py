"""Where a package's installed config files are (ament share directory, or the source tree)."""

from __future__ import annotations

from pathlib import Path


def package_config(package: str, filename: str) -> Path:
    """Path of ``share/<package>/config/<filename>``.

    Looks in the ament index first (a colcon install or our venv's symlinked prefix), then next to
    the package's sources, so the cores also work from a bare checkout in unit tests.
    """
    try:
        from ament_index_python.packages import get_package_share_directory

        path = Path(get_package_share_directory(package)) / "config" / filename
        if path.exists():
            return path
    except Exception:  # noqa: BLE001 - ament index absent or package not registered
        pass
    module = __import__(package)
    path = Path(module.__file__).resolve().parent.parent / "config" / filename
    if not path.exists():
        raise FileNotFoundError(f"{package}: no config/{filename} (looked in the ament index and {path.parent})")
    return path
