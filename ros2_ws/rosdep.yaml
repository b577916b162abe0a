# rosdep keys this workspace needs that rosdistro does not have yet, named as rosdistro's
# CONTRIBUTING asks of PyPI-only packages (python3-<name>-pip). Every other key of the packages'
# package.xml is in rosdistro (rosdep/python.yaml: casadi-pip, python3-filterpy-pip,
# python3-rosbags-pip, python3-numpy, ...); tests/unit/test_packaging.py checks the list.
#
# To let rosdep resolve them (once per machine), then install the workspace's dependencies:
#   echo "yaml file://$PWD/ros2_ws/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-roboat.list
#   rosdep update && rosdep install --from-paths ros2_ws/src --ignore-src -y
python3-mcap-pip:
  '*':
    pip:
      packages: [mcap]
