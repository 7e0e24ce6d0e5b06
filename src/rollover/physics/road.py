"""Road geometry and grip: bank, grade, curvature and friction as functions of travelled
distance (thesis 2.4).

The road frame follows the road's centreline: x along the road, y to the left, z along the
road normal. Its orientation is the road heading (yaw about the vertical, driven by the
curvature through (2.41)), then the grade (pitch, positive uphill) and the bank (roll,
positive lowering the right edge: the same sense as the vehicle's roll).

A road is a table of breakpoints keyed by distance along the road (or, for a tilt table,
by time) with linear interpolation between them and constant values beyond the ends.

The friction factor mu scales the tires' grip as the Magic Formula's lambda_mu does: 1 is
the tire's own friction (its Table B.3-B.5 coefficients), 0.5 a wet or snowy road with half
the peak force at the same cornering stiffness (docs/model.md, "Road friction").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..runtime.jit import jit

# rows of the packed road table
ROAD_KEY, ROAD_BANK, ROAD_GRADE, ROAD_CURVATURE = 0, 1, 2, 3
ROAD_FRICTION = 4  # friction factor mu, dimensionless (1: the tire's own friction)
N_ROAD_ROWS = 5

# the friction factors a road accepts: below 0.05 is ice beyond any tire data, above 2 no road
FRICTION_MIN, FRICTION_MAX = 0.05, 2.0


class RoadError(RolloverError, ValueError):
    """A road description is invalid."""


@dataclass(frozen=True)
class Road:
    """Bank, grade, curvature and friction of a road, tabulated against distance or time.

    Parameters
    ----------
    key : array_like
        Strictly increasing breakpoints: distance along the road [m] (or time [s] when
        ``by_time`` is true).
    bank : array_like
        Bank angle at each breakpoint [rad]; positive lowers the right edge.
    grade : array_like
        Grade angle [rad]; positive uphill.
    curvature : array_like
        Curvature of the centreline [1/m]; positive turns left.
    by_time : bool
        Key the table by time instead of distance (tilt tables, moving platforms).
    friction : array_like, optional
        Friction factor mu at each breakpoint, dimensionless, in [0.05, 2]: it multiplies the
        tires' peak forces (1, the tire's own friction, everywhere when omitted).
    lip : bool
        A tilt table's lip along the low edge stops the low-side tires sliding
        (:func:`rollover.models.tilt_table.tilt_table_lip_rhs`; the full car and the yaw-roll model).
    """

    key: tuple[float, ...]
    bank: tuple[float, ...]
    grade: tuple[float, ...]
    curvature: tuple[float, ...]
    by_time: bool = False
    friction: tuple[float, ...] | None = None
    lip: bool = False

    def __post_init__(self) -> None:
        n = len(self.key)
        if n == 0:
            raise RoadError("a road needs at least one breakpoint")
        if self.friction is None:
            object.__setattr__(self, "friction", (1.0,) * n)
        else:
            object.__setattr__(self, "friction", tuple(float(v) for v in self.friction))
        for name in ("bank", "grade", "curvature", "friction"):
            if len(getattr(self, name)) != n:
                raise RoadError(f"road {name} has {len(getattr(self, name))} values for {n} breakpoints")
        check_friction(self.friction)
        arr = self.table()
        if not np.all(np.isfinite(arr)):
            raise RoadError("road table contains NaN or infinite values")
        if n > 1 and not np.all(np.diff(arr[ROAD_KEY]) > 0):
            raise RoadError("road breakpoints must be strictly increasing")
        worst_bank = math.degrees(float(np.max(np.abs(arr[ROAD_BANK]))))
        if worst_bank > 60:
            raise RoadError(f"road bank of {worst_bank:.4g} deg is beyond +-60 deg (the API takes radians)")
        worst_grade = math.degrees(float(np.max(np.abs(arr[ROAD_GRADE]))))
        if worst_grade > 45:
            raise RoadError(f"road grade of {worst_grade:.4g} deg is beyond +-45 deg (the API takes radians)")
        if np.any(np.abs(arr[ROAD_CURVATURE]) > 1.0):
            raise RoadError("road curvature beyond 1 1/m (radius below 1 m)")

    def table(self) -> np.ndarray:
        """Packed (5, n) float array: key, bank, grade, curvature, friction rows (``ROAD_*``).

        Returns
        -------
        numpy.ndarray
        """
        return np.array([self.key, self.bank, self.grade, self.curvature, self.friction], dtype=np.float64)

    def at(self, key: float) -> tuple[float, float, float]:
        """Bank, grade and curvature at a distance (or time).

        Parameters
        ----------
        key : float
            Distance along the road [m] (time [s] for a time-keyed road).

        Returns
        -------
        tuple of float
            (bank [rad], grade [rad], curvature [1/m]).
        """
        return road_at(self.table(), float(key))

    def friction_at(self, key: float) -> float:
        """Friction factor mu at a distance (or time).

        Parameters
        ----------
        key : float
            Distance along the road [m] (time [s] for a time-keyed road).

        Returns
        -------
        float
            mu, dimensionless.
        """
        return float(road_profile_at(self.table(), float(key))[3])

    # -- constructors --------------------------------------------------------------------
    @classmethod
    def flat(cls) -> Road:
        """A flat, level, straight road.

        Returns
        -------
        Road
        """
        return cls.constant()

    @classmethod
    def constant(
        cls, bank: float = 0.0, grade: float = 0.0, curvature: float = 0.0, friction: float = 1.0
    ) -> Road:
        """A road of constant bank, grade, curvature and friction.

        Parameters
        ----------
        bank : float
            Bank angle [rad].
        grade : float
            Grade angle [rad].
        curvature : float
            Curvature [1/m].
        friction : float
            Friction factor mu, dimensionless, in [0.05, 2] (1: the tire's own friction).

        Returns
        -------
        Road
        """
        return cls((0.0,), (float(bank),), (float(grade),), (float(curvature),), False, (float(friction),))

    @classmethod
    def piecewise(
        cls, breakpoints, bank=None, grade=None, curvature=None, by_time=False, friction=None
    ) -> Road:
        """A road linear between breakpoints; missing profiles are zero (friction: 1).

        Parameters
        ----------
        breakpoints : array_like
            Increasing distances [m] (or times [s] with ``by_time``).
        bank, grade, curvature : array_like, optional
            Values at the breakpoints [rad, rad, 1/m].
        by_time : bool
            Key by time instead of distance.
        friction : array_like, optional
            Friction factor mu at the breakpoints, in [0.05, 2]; 1 everywhere when omitted.

        Returns
        -------
        Road
        """
        n = len(breakpoints)
        zeros = (0.0,) * n

        def tup(a):
            return zeros if a is None else tuple(float(v) for v in a)

        mu = None if friction is None else tuple(float(v) for v in friction)
        return cls(tuple(float(v) for v in breakpoints), tup(bank), tup(grade), tup(curvature), by_time, mu)

    @classmethod
    def tilt_table(
        cls,
        rate: float,
        max_bank: float = math.radians(60),
        start: float = 0.0,
        friction: float = 1.0,
        lip: bool = True,
    ) -> Road:
        """A tilt table: bank raised at a constant rate in time, vehicle at rest.

        As SAE J2180's table it has a lip along the low edge that the low-side tires rest
        against, so a car tips instead of sliding off (docs/procedures.md, "Tilt table").

        Parameters
        ----------
        rate : float
            Tilt rate [rad/s], positive lowers the right side.
        max_bank : float
            Final bank angle [rad].
        start : float
            Time the tilt starts [s].
        friction : float
            Friction factor mu of the table's surface, in [0.05, 2] (1: the tire's own).
        lip : bool
            The low edge's lip (False: a bare table the car may slide off).

        Returns
        -------
        Road
        """
        if rate == 0:
            raise RoadError("tilt rate must be non-zero")
        t_end = start + abs(max_bank / rate)
        table = cls.piecewise(
            [start, t_end],
            bank=[0.0, math.copysign(max_bank, rate)],
            by_time=True,
            friction=[float(friction)] * 2,
        )
        return replace(table, lip=bool(lip))

    @classmethod
    def from_csv(cls, path: str | Path) -> Road:
        """Read a road table: columns ``distance`` (or ``time``) and any of ``bank``,
        ``grade`` (radians) or ``bank_deg``, ``grade_deg``, ``curvature`` [1/m] and
        ``friction`` (the friction factor mu, dimensionless, in [0.05, 2]; 1 when absent).

        Parameters
        ----------
        path : str or Path
            CSV file.

        Returns
        -------
        Road
        """
        try:
            df = pd.read_csv(path)
        except Exception as exc:  # pandas raises many types for a broken file
            raise RoadError(f"{path}: cannot read road CSV: {exc}") from exc
        for col in df.columns:
            values = pd.to_numeric(df[col], errors="coerce")
            if values.isna().any():
                row = int(np.flatnonzero(values.isna().to_numpy())[0])
                raise RoadError(f"{path}: column {col} has a missing or non-numeric value at row {row + 2}")
            df[col] = values
        if "distance" in df:
            key, by_time = df["distance"], False
        elif "time" in df:
            key, by_time = df["time"], True
        else:
            raise RoadError(f"{path}: road CSV needs a 'distance' or 'time' column")
        cols = {}
        for name in ("bank", "grade"):
            if name in df:
                cols[name] = df[name].to_numpy(float)
            elif f"{name}_deg" in df:
                cols[name] = np.radians(df[f"{name}_deg"].to_numpy(float))
        if "curvature" in df:
            cols["curvature"] = df["curvature"].to_numpy(float)
        if "friction" in df:
            mu = df["friction"].to_numpy(float)
            bad = np.flatnonzero(~((mu >= FRICTION_MIN) & (mu <= FRICTION_MAX)))
            if bad.size:
                row = int(bad[0])
                raise RoadError(
                    f"{path}: friction {float(mu[row])!r} at row {row + 2} is outside "
                    f"[{FRICTION_MIN:g}, {FRICTION_MAX:g}] (a dimensionless factor, 1: the tire's own)"
                )
            cols["friction"] = mu
        return cls.piecewise(key.to_numpy(float), by_time=by_time, **cols)

    @property
    def uniform_friction(self) -> float | None:
        """The friction factor when it is the same at every breakpoint, else None.

        Returns
        -------
        float or None
        """
        first = self.friction[0]
        return first if all(v == first for v in self.friction) else None


def check_friction(values) -> None:
    """Refuse friction factors that are not finite or lie outside [0.05, 2].

    Parameters
    ----------
    values : iterable of float
        Friction factors mu.

    Raises
    ------
    RoadError
        Naming the first bad value.
    """
    for v in values:
        if not (math.isfinite(v) and FRICTION_MIN <= v <= FRICTION_MAX):
            raise RoadError(
                f"road friction {v!r} is outside [{FRICTION_MIN:g}, {FRICTION_MAX:g}] "
                "(a dimensionless factor on the tire's grip, 1: the tire's own friction)"
            )


@jit(inline="always")
def road_profile_at(table: np.ndarray, key: float) -> tuple[float, float, float, float]:
    """Bank, grade, curvature and friction at ``key`` by linear interpolation, clamped at the
    ends: one table search for all four."""
    keys = table[ROAD_KEY]
    n = keys.shape[0]
    if n == 1 or key <= keys[0]:
        return table[ROAD_BANK, 0], table[ROAD_GRADE, 0], table[ROAD_CURVATURE, 0], table[ROAD_FRICTION, 0]
    if key >= keys[n - 1]:
        j = n - 1
        return table[ROAD_BANK, j], table[ROAD_GRADE, j], table[ROAD_CURVATURE, j], table[ROAD_FRICTION, j]
    i = np.searchsorted(keys, key) - 1
    w = (key - keys[i]) / (keys[i + 1] - keys[i])
    return (
        table[ROAD_BANK, i] + w * (table[ROAD_BANK, i + 1] - table[ROAD_BANK, i]),
        table[ROAD_GRADE, i] + w * (table[ROAD_GRADE, i + 1] - table[ROAD_GRADE, i]),
        table[ROAD_CURVATURE, i] + w * (table[ROAD_CURVATURE, i + 1] - table[ROAD_CURVATURE, i]),
        table[ROAD_FRICTION, i] + w * (table[ROAD_FRICTION, i + 1] - table[ROAD_FRICTION, i]),
    )


@jit(inline="always")
def road_at(table: np.ndarray, key: float) -> tuple[float, float, float]:
    """Bank, grade, curvature at ``key`` by linear interpolation, clamped at the ends."""
    bank, grade, curvature, _ = road_profile_at(table, key)
    return bank, grade, curvature


@jit(inline="always")
def gravity_in_road_frame(bank: float, grade: float, g: float) -> tuple[float, float, float]:
    """Gravity per unit mass in road axes, thesis (2.37) with bank and grade about the
    road's own axes (so it does not depend on the road heading)."""
    cg = math.cos(grade)
    return -g * math.sin(grade), -g * cg * math.sin(bank), -g * cg * math.cos(bank)
