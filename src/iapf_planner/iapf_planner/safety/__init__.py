"""The safety layer around the planner: the collision monitor and stopping bound, the evasion of moving obstacles, the progress checker and recoveries."""
