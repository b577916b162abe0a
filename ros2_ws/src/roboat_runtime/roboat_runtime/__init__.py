"""The ROS runtime shared by every node: the topic contract as data, declarative parameters, the
domain lease, run statistics, and (``roboat_runtime.ros``) the node base, the process runner, QoS
and message conversions. The vessel model lives apart, in roboat_model."""
