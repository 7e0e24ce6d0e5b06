"""Nonlinear suspension: progressive spring with bump and rebound stops, thesis (2.29).

The spring of the thesis is K(H) H with K = C1 exp(C2 (H - C3)); the bump stop adds a
stiff linear rate past ``bump_travel`` of compression beyond static, the rebound stop past
``rebound_travel`` of extension. Anti-roll bars add k (H_i - H_opposite) per corner.
"""

from __future__ import annotations

import math

import numpy as np

from ..runtime.jit import jit
from . import params as P


@jit(inline="always")
def spring_force(p: np.ndarray, spring_slot: int, compression: float, static: float) -> float:
    """Spring plus stop force of one corner [N], positive pushing the body up."""
    c1 = p[spring_slot]
    c2 = p[spring_slot + 1]
    c3 = p[spring_slot + 2]
    f = c1 * math.exp(c2 * (compression - c3)) * compression
    bump = compression - (static + p[P.BUMP_TRAVEL])
    if bump > 0.0:
        f += p[P.BUMP_STIFFNESS] * bump
    rebound = (static - p[P.REBOUND_TRAVEL]) - compression
    if rebound > 0.0:
        f -= p[P.REBOUND_STIFFNESS] * rebound
    return f
