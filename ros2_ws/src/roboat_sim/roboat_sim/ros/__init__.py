"""ROS glue of the plant: core outputs -> messages (the only modules here that import ROS messages)."""
