"""Parameter fields with unit, source and allowed range, and one clear error.

Every physics parameter of the project is declared with :func:`param`, which
records its unit, the source of its default (a thesis table or equation, or
"chosen: why") and its allowed range.  Dataclasses deriving from
:class:`Validated` check every field against that range on construction (and on
``dataclasses.replace``), so bad input stops with one message naming the field,
the value and the allowed range.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any


class ParameterError(ValueError):
    """A parameter is outside its allowed range; the message names field, value, range."""


def _fmt_range(lo, hi, lo_open, hi_open) -> str:
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"{left}{lo_s}, {hi_s}{right}"


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None,
                lo_open: bool = False, hi_open: bool = False, allow_inf: bool = False) -> float:
    """Return ``value`` if it is a number inside the range, else raise ParameterError.

    NaN is always rejected; +-inf only with ``allow_inf`` (e.g. the last, unbounded layer).
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number; allowed range "
                             f"{_fmt_range(lo, hi, lo_open, hi_open)}") from None
    bad = math.isnan(v) or (math.isinf(v) and not allow_inf)
    if lo is not None:
        bad |= v <= lo if lo_open else v < lo
    if hi is not None:
        bad |= v >= hi if hi_open else v > hi
    if bad:
        raise ParameterError(f"{name} = {value!r} is outside the allowed range "
                             f"{_fmt_range(lo, hi, lo_open, hi_open)}")
    return v


def check_choice(name: str, value: Any, choices) -> Any:
    """Return ``value`` if it is one of ``choices``, else raise ParameterError."""
    if value not in choices:
        raise ParameterError(f"{name} = {value!r} is not allowed; choose one of {sorted(choices)}")
    return value


def _is_number(value) -> bool:
    """A real number (int, float or a numpy scalar of either), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def param(default, unit: str, source: str, lo=None, hi=None, lo_open=False, hi_open=False,
          choices=None, allow_inf=False, doc: str = "", bounds: str = ""):
    """A dataclass field carrying unit, source of the default and the allowed range;
    ``bounds`` says where the range comes from (shown with a rejected value)."""
    meta = dict(unit=unit, source=source, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                choices=choices, allow_inf=allow_inf, doc=doc, bounds=bounds)
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


class Validated:
    """Mixin for frozen parameter dataclasses: range-check every :func:`param` field.

    Subclasses may add cross-field checks in ``_check`` (called after the field checks).
    """

    def __post_init__(self):
        prefix = type(self).__name__
        for f in dataclasses.fields(self):
            m = f.metadata
            if not m:
                continue
            value = getattr(self, f.name)
            if m.get("choices") is not None:
                check_choice(f"{prefix}.{f.name}", value, m["choices"])
            elif _is_number(f.default):
                if not _is_number(value):     # float() would accept "1e3"
                    rng = _fmt_range(m["lo"], m["hi"], m["lo_open"], m["hi_open"])
                    raise ParameterError(f"{prefix}.{f.name} = {value!r} is not a number; "
                                         f"allowed range {rng}")
                try:
                    check_range(f"{prefix}.{f.name}", value, m["lo"], m["hi"], m["lo_open"],
                                m["hi_open"], m["allow_inf"])
                except ParameterError as err:
                    if not m["bounds"]:
                        raise
                    raise ParameterError(f"{err} ({m['bounds']})") from None
                if isinstance(f.default, int) and value != int(value):
                    raise ParameterError(f"{prefix}.{f.name} = {value!r} is not a whole number")
        self._check()

    def _check(self) -> None:
        """Cross-field checks; override in subclasses."""

    @classmethod
    def describe(cls) -> list[dict]:
        """Rows of (field, default, unit, range, source) for documentation and reports."""
        rows = []
        for f in dataclasses.fields(cls):
            m = f.metadata
            if not m:
                continue
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            rng = (sorted(m["choices"]) if m.get("choices") is not None
                   else _fmt_range(m["lo"], m["hi"], m["lo_open"], m["hi_open"]))
            rows.append(dict(field=f.name, default=default, unit=m["unit"], range=rng,
                             source=m["source"], doc=m["doc"], bounds=m["bounds"]))
        return rows
