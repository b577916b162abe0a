from setuptools import find_packages, setup

package_name = "roboat_runtime"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Roboat maintainers",
    maintainer_email="roboat-dev@example.org",
    description="ROS runtime of the Roboat nodes: topic contract, declarative parameters, node base, process runner, QoS, conversions",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
