"""The packages as ROS tooling sees them: every package.xml declares each import its code makes,
with keys rosdep knows, so ``rosdep install`` and colcon give a workspace that runs; every module
with a ``main()`` runs with ``python -m``; ``colcon test`` reaches the suite.

The keys were checked against ros/rosdistro at 8468e88 (2026-08-22): rosdep/python.yaml for the
Python libraries (PyPI-only ones are ``*-pip`` keys), jazzy/distribution.yaml for the ROS
packages. What rosdistro lacks is defined in ros2_ws/rosdep.yaml (python3-mcap-pip)."""

from __future__ import annotations

import ast
import configparser
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from roboat_runtime import contract

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "ros2_ws" / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists())

# top-level Python module -> its rosdep key (rosdistro's rosdep/python.yaml, or ros2_ws/rosdep.yaml)
PYTHON_KEYS = {
    "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib", "mpl_toolkits": "python3-matplotlib", "psutil": "python3-psutil", "pytest": "python3-pytest",
    "casadi": "casadi-pip", "filterpy": "python3-filterpy-pip", "rosbags": "python3-rosbags-pip",
    "mcap": "python3-mcap-pip", "PIL": "python3-pil",
}
# the keys of PYTHON_KEYS that rosdistro has (the others must be in ros2_ws/rosdep.yaml)
ROSDISTRO_PYTHON_KEYS = {
    "python3-numpy", "python3-scipy", "python3-yaml", "python3-matplotlib", "python3-psutil", "python3-pytest",
    "casadi-pip", "python3-filterpy-pip", "python3-rosbags-pip", "python3-pil",
}
# ROS 2 Jazzy packages (jazzy/distribution.yaml), imported under their own name
ROS_PACKAGES = {
    "rclpy", "rcl_interfaces", "builtin_interfaces", "rosgraph_msgs", "std_msgs", "std_srvs", "geometry_msgs",
    "sensor_msgs", "nav_msgs", "diagnostic_msgs", "trajectory_msgs", "visualization_msgs", "tf2_msgs",
    "ament_index_python",
}
# imports a package.xml may leave out, and why
UNDECLARED = {
    ("roboat_bringup", "roboat_testbed"): "only `roboat bench` imports it, and roboat_testbed exec_depends on "
                                          "roboat_bringup: declaring it would make a dependency cycle",
}


def declared(package: str) -> dict[str, set[str]]:
    """{"run": exec_depend and depend keys, "test": test_depend keys} of ``package``'s package.xml."""
    root = ET.parse(SRC / package / "package.xml").getroot()
    run = {e.text.strip() for tag in ("exec_depend", "depend") for e in root.iter(tag)}
    return {"run": run, "test": {e.text.strip() for e in root.iter("test_depend")}}


def imports(package: str) -> dict[str, str]:
    """{top-level module: a file importing it} over ``package``'s code, lazy imports included;
    the standard library and the package itself left out."""
    found: dict[str, str] = {}
    for path in sorted((SRC / package / package).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top != package:
                    found.setdefault(top, str(path.relative_to(SRC)))
    return found


def key_of(module: str) -> str:
    if module in PACKAGES or module in ROS_PACKAGES:
        return module
    if module in PYTHON_KEYS:
        return PYTHON_KEYS[module]
    raise AssertionError(f"import {module!r}: unknown to this test; add it to PYTHON_KEYS with its rosdep key "
                         "(rosdistro's rosdep/python.yaml, else a python3-<name>-pip key in ros2_ws/rosdep.yaml)")


def workspace_keys() -> set[str]:
    return set(yaml.safe_load((REPO / "ros2_ws" / "rosdep.yaml").read_text()))


@pytest.mark.parametrize("package", PACKAGES)
def test_every_import_is_declared(package):
    run = declared(package)["run"]
    missing = {module: where for module, where in imports(package).items()
               if key_of(module) not in run and (package, module) not in UNDECLARED}
    assert not missing, f"{package}/package.xml lacks the keys of {missing}"


@pytest.mark.parametrize("package", PACKAGES)
def test_every_key_is_one_rosdep_resolves(package):
    known = ROSDISTRO_PYTHON_KEYS | ROS_PACKAGES | set(PACKAGES) | workspace_keys()
    keys = declared(package)["run"] | declared(package)["test"]
    assert keys <= known, f"{package}: keys rosdep does not know: {sorted(keys - known)}"


@pytest.mark.parametrize("package", PACKAGES)
def test_no_python_library_is_declared_unused(package):
    used = {PYTHON_KEYS[m] for m in imports(package) if m in PYTHON_KEYS}
    unused = (declared(package)["run"] & set(PYTHON_KEYS.values())) - used
    assert not unused, f"{package} declares {sorted(unused)} but imports none of it"


def test_the_workspace_defines_only_keys_rosdistro_lacks():
    own = workspace_keys()
    assert own == set(PYTHON_KEYS.values()) - ROSDISTRO_PYTHON_KEYS
    for key, rule in yaml.safe_load((REPO / "ros2_ws" / "rosdep.yaml").read_text()).items():
        assert key.startswith("python3-") and key.endswith("-pip") and rule["*"]["pip"]["packages"], key


def test_the_runtime_declares_the_message_packages_it_imports_by_name():
    # roboat_runtime.ros.qos.message_class imports every contract topic's type from its name
    by_name = {spec.msg_type.split("/")[0] for spec in contract.TOPICS}
    assert by_name <= declared("roboat_runtime")["run"], by_name - declared("roboat_runtime")["run"]


@pytest.mark.parametrize("package", PACKAGES)
def test_every_module_with_a_main_runs_with_python_m(package):
    lacking = []
    for path in sorted((SRC / package / package).rglob("*.py")):
        body = ast.parse(path.read_text()).body
        has_main = any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in body)
        guarded = any(isinstance(n, ast.If) and ast.unparse(n.test) in ("__name__ == '__main__'", "__name__ == \"__main__\"")
                      for n in body)
        if has_main and not guarded:
            lacking.append(str(path.relative_to(SRC)))
    assert not lacking, f"main() without an `if __name__ == \"__main__\":` guard: {lacking}"


def test_colcon_test_runs_the_suite_with_the_repositorys_settings():
    """colcon test runs ``python -m pytest`` in each package's directory that has a pytest test
    dependency; roboat_testbed (which depends on every other package) is the one, and its
    [tool:pytest] is the root pytest.ini's with testpaths pointing at tests/."""
    setup_py = (SRC / "roboat_testbed" / "setup.py").read_text()
    assert 'extras_require={"test": ["pytest"]}' in setup_py
    others = [p for p in PACKAGES if p != "roboat_testbed" and "extras_require" in (SRC / p / "setup.py").read_text()]
    assert not others, f"the suite would run once per package: {others}"
    ours, root = configparser.ConfigParser(), configparser.ConfigParser()
    ours.read(SRC / "roboat_testbed" / "setup.cfg")
    root.read(REPO / "pytest.ini")
    ours_opts, root_opts = dict(ours["tool:pytest"]), dict(root["pytest"])
    paths = ours_opts.pop("testpaths").split()
    assert [(SRC / "roboat_testbed" / p).resolve() for p in paths] == [(REPO / p).resolve() for p in
                                                                         root_opts.pop("testpaths").split()]
    assert ours_opts == root_opts
