"""Running the node graph: its description (nodes, parameter files, arguments), the process launcher with supervision, the in-process runner and the ground-truth probe."""
