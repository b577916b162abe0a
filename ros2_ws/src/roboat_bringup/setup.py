from glob import glob

from setuptools import find_packages, setup

package_name = "roboat_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.xml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Roboat maintainers",
    maintainer_email="roboat-dev@example.org",
    description="Orchestrator (the replacement for ros2 launch), MCAP recorder, scenarios, run report and benchmarks.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder_node = roboat_bringup.recorder_node:main",
            "roboat_host = roboat_bringup.ros.host:main",
            "roboat = roboat_bringup.cli:main",
        ],
    },
)
