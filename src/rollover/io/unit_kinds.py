"""The kinds of unit a log's column may be declared in: units by kind and each column's kind.

``--unit meas_ay=g`` declares a unit of an acceleration; :func:`unit_kind_problem` refuses a
unit of another kind (a speed's for an acceleration) and names the units of the right one
(:func:`allowed_units`). :mod:`rollover.io.logs` converts the declared units to SI.
"""

from __future__ import annotations

# unit name (lower case) -> its kind; "any" (si) fits every kind
UNIT_KINDS = {
    "si": "any",
    "m": "length",
    "mm": "length",
    "m/s": "speed",
    "km/h": "speed",
    "mph": "speed",
    "m/s^2": "acceleration",
    "g": "acceleration",
    "rad": "angle",
    "deg": "angle",
    "rad/s": "angular rate",
    "deg/s": "angular rate",
    "s": "time",
    "ms": "time",
    "us": "time",
    "ns": "time",
    "n": "force",
    "kn": "force",
}

# our column -> its kind (the unit declared for it must be of this kind)
COLUMN_KINDS = {
    "t": "time",
    "meas_vx": "speed",
    "meas_ay": "acceleration",
    "meas_yaw_rate": "angular rate",
    "meas_roll_rate": "angular rate",
    "meas_susp_fl": "length",
    "meas_susp_fr": "length",
    "meas_susp_rr": "length",
    "meas_susp_rl": "length",
    "meas_tilt": "angle",
    "meas_handwheel": "angle",
    "road_bank": "angle",
    "road_grade": "angle",
    "roll": "angle",
    "ltr": "ratio",
    "imu_ax": "acceleration",
    "imu_ay": "acceleration",
    "imu_az": "acceleration",
    "imu_roll_rate": "angular rate",
    "imu_pitch_rate": "angular rate",
    "imu_yaw_rate": "angular rate",
}


def allowed_units(kind: str) -> list[str]:
    """The unit names of a kind (``si`` fits every kind).

    Parameters
    ----------
    kind : str
        ``time``, ``speed``, ``acceleration``, ``angle``, ``angular rate``, ``length``,
        ``force`` or ``ratio``.

    Returns
    -------
    list of str
    """
    return ["si", *(u for u, k in UNIT_KINDS.items() if k == kind)]


def kind_article(kind: str) -> str:
    """``an`` before a kind that starts with a vowel, else ``a``.

    Parameters
    ----------
    kind : str
        A kind (``acceleration``, ``speed`` ...).

    Returns
    -------
    str
    """
    return "an" if kind[:1] in ("a", "e", "i", "o", "u") else "a"


def unit_kind_problem(column: str, unit: str) -> str | None:
    """Why ``unit`` cannot be the unit of ``column`` (a unit of another kind), or None.

    Parameters
    ----------
    column : str
        Our column name (``meas_ay`` ...); a column of unknown kind takes any unit.
    unit : str
        The declared unit (a :data:`UNIT_KINDS` name; an unknown one is not judged here).

    Returns
    -------
    str or None
        ``"meas_ay is an acceleration: km/h is a speed; its units: si, m/s^2, g"``.
    """
    kind = COLUMN_KINDS.get(column)
    have = UNIT_KINDS.get(unit.strip().lower())
    if kind is None or have is None or have == "any" or have == kind:
        return None
    return (
        f"{column} is {kind_article(kind)} {kind}: {unit} is a unit of {have}; "
        f"its units: {', '.join(allowed_units(kind))}"
    )
