"""rclpy glue of the orchestrator (the run monitor) and the report's bag reader."""
