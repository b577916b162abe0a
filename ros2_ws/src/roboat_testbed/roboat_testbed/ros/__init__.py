"""rclpy side of the testbed."""
