"""Bags and traces: rosbag2's MCAP layout, the recorder and player, recovery, the deterministic re-run of a bag, and the Rerun bridge and converter."""
