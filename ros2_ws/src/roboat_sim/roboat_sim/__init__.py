"""Plant node: integrates the floating structure and serves every module's IMU and LiDAR odometry (the hardware contract of roboat_runtime.contract)."""
