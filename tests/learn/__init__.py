"""Tests of qnav.learn."""
