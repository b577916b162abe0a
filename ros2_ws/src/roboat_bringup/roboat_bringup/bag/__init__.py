"""rosbag2-compatible MCAP bags without rosbag2: writer, message definitions, repair, reader."""
