"""Tests of qnav.planners."""
