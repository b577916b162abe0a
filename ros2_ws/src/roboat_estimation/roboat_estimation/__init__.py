"""One EKF node per robot fusing its own IMU and LiDAR odometry into pose, body velocity and body acceleration."""
