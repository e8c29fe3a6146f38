"""Tests of qnav.world."""
