"""House rule 1: the math lives in modules that never import rclpy."""

import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "ros2_ws" / "src"


def core_modules() -> list[str]:
    """Every module of every package except ROS glue: ``<pkg>.ros.*`` and ``*_node`` modules."""
    names = []
    for pkg_dir in sorted(p for p in SRC.iterdir() if (p / p.name / "__init__.py").exists()):
        for path in sorted((pkg_dir / pkg_dir.name).rglob("*.py")):
            parts = list(path.relative_to(pkg_dir).with_suffix("").parts)
            if "ros" in parts[1:] or parts[-1].endswith("_node") or parts[-1] == "__main__":
                continue
            if parts[-1] == "__init__":
                parts = parts[:-1]
            names.append(".".join(parts))
    return sorted(set(names))


def test_there_are_core_modules_to_check():
    mods = core_modules()
    for expected in ("roboat_model.vessel", "roboat_model.allocation", "roboat_model.structure"):
        assert expected in mods


@pytest.mark.parametrize("module", core_modules())
def test_core_module_imports_without_rclpy(module):
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'rclpy' or name.startswith('rclpy.'):\n"
        "            raise ImportError('rclpy is blocked in core modules')\n"
        "sys.meta_path.insert(0, Block())\n"
        f"import {module}\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr[-2000:]
