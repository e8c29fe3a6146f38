"""JSON that every reader accepts: a float that is not finite (an interval never made, a length
that does not exist) is written as ``null``.

Python's ``json`` writes ``NaN`` and ``Infinity`` by default, which strict parsers (``jq``,
JavaScript's ``JSON.parse``, most languages' standard readers) refuse. qnav's JSON outputs, the
files it writes and the ``--json`` of its commands, go through :func:`json_text` instead."""

from __future__ import annotations

import json
import math
from typing import Any


def finite_or_none(value: Any) -> Any:
    """``value`` with every float that is not finite replaced by ``None``, in nested dicts, lists
    and tuples (tuples become lists, as JSON has them); numpy scalars are read as Python's."""
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "item") and getattr(value, "shape", None) == ():  # a numpy scalar
        return finite_or_none(value.item())
    return value


def json_text(value: Any, indent: int | None = None) -> str:
    """``json.dumps(value, indent=indent)`` with every non-finite float written as ``null``; it
    never writes ``NaN`` or ``Infinity``."""
    return json.dumps(finite_or_none(value), indent=indent, allow_nan=False)
