"""Global guidance (the paper's Section 7 proposal): an online occupancy grid of the scans, a global path on it, and the carrot the IAPF is attracted to."""
