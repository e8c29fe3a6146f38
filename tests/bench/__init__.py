"""Tests of the benchmarks (a package: helper modules here do not shadow tests/conftest.py)."""
