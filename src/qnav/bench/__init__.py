"""Benchmarks: speed against peers measured in the same run (``qnav bench astar|train|scaling``),
printed as ratios, and suites of maps x regimes x planners x seeds (``qnav bench suite``)."""
