"""Follower node: the paper's communication-free consensus law on the robot's own estimate."""
