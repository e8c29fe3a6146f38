"""The names of the suites shipped in ``qnav/bench/suites/NAME.toml``: apart from the suite
package, so ``qnav bench suite --help`` names them without importing it."""

from __future__ import annotations

#: The suites shipped in ``qnav/bench/suites/NAME.toml``.
SHIPPED = ("smoke", "paper", "movingai", "moving", "large", "generalise", "unknown")
