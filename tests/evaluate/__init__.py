"""Tests of qnav.evaluate."""
