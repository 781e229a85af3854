"""What counts as a number in the files and options the engine reads."""

from __future__ import annotations

import math
import numbers


def is_real(value: object) -> bool:
    """A finite number: not true/false, not text, not an int too large for a float (numpy's count)."""
    kind = type(value)
    if kind is float:  # the usual cases first, without the abstract class's check
        return math.isfinite(value)
    if kind is not int and (isinstance(value, bool) or not isinstance(value, numbers.Real)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False
