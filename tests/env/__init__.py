"""Tests of qnav.env."""
