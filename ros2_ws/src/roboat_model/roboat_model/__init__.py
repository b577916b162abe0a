"""Shared core of the Roboat team (pure Python: no rclpy outside ``roboat_runtime.ros``)."""
