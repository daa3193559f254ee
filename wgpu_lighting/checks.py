"""Small validators shared by the scene model and the mesh type.

Each returns the cleaned value (a tuple of Python floats, a float, ...) or raises
:class:`SceneError` naming the field and the rule.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from .errors import SceneError

LONGEST_SHOWN_INTEGER = 24
"""Digits of an integer an error message shows whole; a longer one is shown by its first and
last digits and its length, so that a 400-digit value still makes a one-line message."""


def format_number(value: Any) -> str:
    """A number as an error message shows it: whole floats without ``.0``, huge integers
    shortened."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**LONGEST_SHOWN_INTEGER:
        return _long_integer(value)
    return repr(value) if isinstance(value, str) else str(value)


def _long_integer(value: int) -> str:
    """``123456...789012 (an integer of 401 digits)``, without str(value), which Python refuses
    beyond 4300 digits."""
    magnitude = abs(value)
    digits = int(math.log10(magnitude)) + 1
    digits += (magnitude >= 10**digits) - (magnitude < 10 ** (digits - 1))  # log10 rounds near powers of 10
    head, tail = magnitude // 10 ** (digits - 6), magnitude % 10**6
    return f"{'-' if value < 0 else ''}{head}...{tail:06d} (an integer of {digits} digits)"


FLOAT32_MAX = 3.4028234663852886e38
"""The largest float32: every value reaches the GPU as one, and a larger one would be infinite there."""


def real(field: str, value: Any) -> float:
    """A finite real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise SceneError(field, f"{value!r} is not a number")
    try:
        x = float(value)
    except OverflowError:  # an integer (or a Fraction) beyond the largest float, about 1.8e308
        raise SceneError(field, f"{format_number(value)} is too large (values must be finite)") from None
    except (TypeError, ValueError):  # has __float__ but refuses, as a numpy array of several values does
        raise SceneError(field, f"{value!r} is not a number") from None
    if math.isnan(x):
        raise SceneError(field, "NaN is not allowed")
    if math.isinf(x):
        raise SceneError(field, f"{format_number(x)} is not allowed (values must be finite)")
    if abs(x) > FLOAT32_MAX:
        raise SceneError(field, f"{x:g} is beyond float32's range (the GPU's; at most {FLOAT32_MAX:.6g} in magnitude)")
    return x


def non_negative(field: str, value: Any) -> float:
    x = real(field, value)
    if x < 0:
        raise SceneError(field, f"{format_number(x)} is negative; it must be >= 0")
    return x


def positive(field: str, value: Any) -> float:
    x = real(field, value)
    if x <= 0:
        raise SceneError(field, f"{format_number(x)} must be > 0")
    return x


def in_range(field: str, value: Any, lo: float, hi: float) -> float:
    x = real(field, value)
    if not lo <= x <= hi:
        raise SceneError(field, f"{format_number(x)} is not in [{format_number(lo)}, {format_number(hi)}]")
    return x


def vector(field: str, value: Any, n: int) -> tuple[float, ...]:
    """A tuple of ``n`` finite floats; the message names the bad component."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise SceneError(field, f"{value!r} is not a sequence of {n} numbers")
    items = list(value)
    if len(items) != n:
        raise SceneError(field, f"has {len(items)} components; it needs {n}")
    return tuple(real(f"{field}[{i}]", v) for i, v in enumerate(items))


def sequence(field: str, value: Any) -> tuple:
    """The items of a list-like value (not a string or a mapping) as a tuple."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise SceneError(field, f"{value!r} is not a sequence")
    return tuple(value)


def text(field: str, value: Any) -> str:
    if not isinstance(value, str):
        raise SceneError(field, f"{value!r} is not a string")
    return value


def nonzero_vector(field: str, value: Any, n: int = 3) -> tuple[float, ...]:
    v = vector(field, value, n)
    if math.fsum(c * c for c in v) == 0.0:
        raise SceneError(field, f"{format_vector(v)} has zero length; a direction must be non-zero")
    return v


def matrix4(field: str, value: Any) -> tuple[tuple[float, ...], ...]:
    """A 4x4 matrix given as four rows of four numbers (row-major, column vectors: p' = M p)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise SceneError(field, f"{value!r} is not a 4x4 matrix")
    rows = [list(r) if isinstance(r, Iterable) and not isinstance(r, (str, bytes)) else r for r in value]
    if len(rows) != 4:
        raise SceneError(field, f"has {len(rows)} rows; a 4x4 matrix needs 4")
    return tuple(vector(f"{field}[{i}]", r, 4) for i, r in enumerate(rows))


def choice(field: str, value: Any, options: Iterable[str]) -> str:
    options = tuple(options)
    if value not in options:
        raise SceneError(field, f"{value!r} is not one of {', '.join(map(repr, options))}")
    return value


def boolean(field: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise SceneError(field, f"{value!r} is not true or false")
    return value


def format_vector(v: tuple[float, ...]) -> str:
    """A vector as an error message shows it: ``(1, 0.5, 0)``."""
    return "(" + ", ".join(format_number(c) for c in v) + ")"
