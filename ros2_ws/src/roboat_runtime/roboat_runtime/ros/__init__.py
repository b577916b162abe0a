"""Thin rclpy helpers shared by every node: parameters, QoS from the contract, conversions, the
process runner. Everything that imports rclpy lives here or in a package's ``*_node`` modules."""
