"""ROS glue of the follower: message conversions and diagnostics (the node is ``follower_node``)."""
