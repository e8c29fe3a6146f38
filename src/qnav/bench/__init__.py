"""Benchmarks, printed as ratios against peers measured in the same run (``qnav bench ...``)."""
