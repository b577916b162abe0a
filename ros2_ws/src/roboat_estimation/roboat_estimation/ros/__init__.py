"""ROS glue of roboat_estimation: message conversions (the cores never import rclpy or messages)."""
