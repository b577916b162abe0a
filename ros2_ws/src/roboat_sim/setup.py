from glob import glob

from setuptools import find_packages, setup

package_name = "roboat_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Roboat maintainers",
    maintainer_email="roboat-dev@example.org",
    description="Plant node: integrates the floating structure and serves every module's IMU and LiDAR odometry (the hardware contract of roboat_runtime.contract).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant_node = roboat_sim.plant_node:main",
        ],
    },
)
