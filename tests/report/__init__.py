"""Tests of qnav.report."""
