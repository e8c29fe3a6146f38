"""The ``slow`` marker that tests carry (``@pytest.mark.slow``) is registered, so that
``--strict-markers`` accepts it and ``pytest -m "not slow"`` (``make test-fast``) can leave them out."""

from __future__ import annotations

import pytest


def test_the_slow_marker_is_registered(pytestconfig: pytest.Config) -> None:
    assert any(line.split(":")[0].strip() == "slow" for line in pytestconfig.getini("markers"))
