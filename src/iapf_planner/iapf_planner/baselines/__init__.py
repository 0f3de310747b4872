"""Baselines the benchmarks compare against: the dynamic window approach (Fox, Burgard, Thrun 1997)."""
