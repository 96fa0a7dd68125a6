"""The values one key of a batch spec's grid takes, with the caps that keep a spec from expanding without end."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from zoco.errors import ConfigError
from zoco.files import short

MAX_JOBS = 1_000_000
"""The most jobs (and values of one grid key) a spec may expand to."""


def choices(key: str, raw: Any) -> list[Any]:
    """The values of grid key `key`: a list, one value, or `{range: ...}` / `{linspace: [first, last, count]}`."""
    if isinstance(raw, dict) and len(raw) == 1 and next(iter(raw)) in ("range", "linspace"):
        kind, args = next(iter(raw.items()))
        args = args if isinstance(args, list) else [args]
        if not args or not all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a)
                               for a in args):
            raise ConfigError(f"spec grid {key!r}: {kind} takes finite numbers, got {short(args)}")
        values = _linspace(key, args) if kind == "linspace" else _range(key, args)
    elif isinstance(raw, list):
        values = raw
    else:
        values = [raw]
    if not values:
        raise ConfigError(f"spec grid {key!r}: no values")
    return values


def _linspace(key: str, args: list) -> list[float]:
    if len(args) != 3 or not isinstance(args[2], int) or not 1 <= args[2] <= MAX_JOBS:
        raise ConfigError(f"spec grid {key!r}: linspace takes [first, last, count], count 1 to {MAX_JOBS:,}")
    return [round(float(v), 12) for v in np.linspace(*args)]


def _range(key: str, args: list) -> list:
    if len(args) > 3:
        raise ConfigError(f"spec grid {key!r}: range takes N, [start, stop] or [start, stop, step]")
    start, stop, step = ([0, *args, 1] if len(args) == 1 else [*args, 1])[:3]
    if step == 0:
        raise ConfigError(f"spec grid {key!r}: range step must not be 0")
    span = (stop - start) / step  # may overflow to inf for huge finite bounds; compared before rounding
    if span > MAX_JOBS:
        raise ConfigError(f"spec grid {key!r}: range has more than {MAX_JOBS:,} values")
    count = max(0, math.ceil(span - 1e-9))
    if all(isinstance(a, int) for a in (start, stop, step)):
        return list(range(start, stop, step))
    return [round(start + i * step, 12) for i in range(count)]
