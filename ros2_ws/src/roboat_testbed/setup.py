from setuptools import find_packages, setup

package_name = "roboat_testbed"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    # colcon test runs pytest in this directory: the repository's suite (setup.cfg [tool:pytest])
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="Roboat maintainers",
    maintainer_email="roboat-dev@example.org",
    description="Offline simulators (sensor data, closed loops) and the benchmarks; used by tests and roboat bench",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
