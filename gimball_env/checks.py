"""Argument checks shared by every parameter object, the env and the CLIs.

Each check takes the parameter's name and returns the value converted to its
plain Python type, or raises:

- ``TypeError`` for a value of the wrong kind (a string, ``None``, a bool or a
  complex number where a real number is wanted, a float where an integer is
  wanted), naming the parameter and the kind it takes;
- ``ValueError`` for a value of the right kind outside what is allowed (NaN,
  infinity, out of range), naming the parameter and the allowed range.

Booleans are refused as numbers (``frame_skip=True`` is a mistake, not 1), and
numbers given as strings (``"0.2"``) are refused: the caller decides where
text is parsed (the CLIs parse ``key=value`` with :func:`ast.literal_eval`).
"""

from __future__ import annotations

import difflib
import math
import numbers
from typing import Iterable

import numpy as np


def describe(value) -> str:
    """``value`` as an error message quotes it: its repr, cut to 60 characters."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def real(
    name: str, value, *, lo: float | None = None, hi: float | None = None, lo_open: bool = True, hi_open: bool = False
) -> float:
    """A finite real number in the interval given by ``lo``/``hi`` (open or closed ends)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {describe(value)}")
    try:
        v = float(value)
    except (OverflowError, ValueError):  # an int too large for a float
        raise ValueError(f"{name} must be a finite real number, got {describe(value)}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite real number, got {describe(value)}")
    below = lo is not None and (v <= lo if lo_open else v < lo)
    above = hi is not None and (v >= hi if hi_open else v > hi)
    if below or above:
        raise ValueError(f"{name} must be in {interval(lo, hi, lo_open, hi_open)}, got {describe(value)}")
    return v


def did_you_mean(name, options) -> str:
    """ " (did you mean 'x'?)" for the option closest to ``name``, or "" when none is close."""
    close = difflib.get_close_matches(str(name), list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def interval(lo, hi, lo_open=True, hi_open=False) -> str:
    left = "-inf" if lo is None else f"{lo:g}"
    right = "inf" if hi is None else f"{hi:g}"
    return f"{'(' if lo_open or lo is None else '['}{left}, {right}{')' if hi_open or hi is None else ']'}"


def integer(name: str, value, *, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (Python or numpy; not a bool, not a float) in [lo, hi]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {describe(value)}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(
            f"{name} must be an integer in [{lo if lo is not None else '-inf'}, "
            f"{hi if hi is not None else 'inf'}], got {v}"
        )
    return v


def flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {describe(value)}")
    return bool(value)


def choice(name: str, value, options: Iterable[str]) -> str:
    options = tuple(options)
    if not isinstance(value, str):
        raise TypeError(f"{name} must be one of {options}, got {type(value).__name__} {describe(value)}")
    if value not in options:
        raise ValueError(f"{name} must be one of {options}, got {describe(value)}")
    return value


def optional(check, name: str, value, **kw):
    """``None``, or what ``check`` accepts."""
    return None if value is None else check(name, value, **kw)
