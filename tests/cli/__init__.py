"""Tests of the qnav command line (a package, so its conftest does not shadow tests/conftest.py)."""
