"""Physical constants and the unit factors used at the edges (CLI, reports, figures).

Everything inside the library is SI with angles in radians; multiply a value in the unit
on the left by the factor to get SI (``50 * MPH`` is 22.35 m/s), divide to go back.
"""

from __future__ import annotations

import math

GRAVITY = 9.81  # m/s^2, thesis Table B.1 (the documents' value, not standard gravity 9.80665)
DEG = math.pi / 180.0  # rad per degree
KMH = 1.0 / 3.6  # m/s per km/h
MPH = 0.44704  # m/s per mile per hour (exact)
INCH = 0.0254  # m per inch (exact)
