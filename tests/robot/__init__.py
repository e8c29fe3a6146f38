"""Tests of qnav.robot."""
