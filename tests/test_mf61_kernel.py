"""The compiled MF 6.1 kernel (coefficients folded at load time, shortcuts for zero terms) against a
straightforward evaluation of the same equations in plain Python with the math module."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from rollover.physics import mf61
from rollover.vehicle import tir

SAMPLE = Path(__file__).parent / "data" / "tires" / "sample_mf61.tir"
EPS = 1e-6


def _sgn(x):
    return 1.0 if x >= 0.0 else -1.0


def _eps(x):
    return x + (EPS if x >= 0.0 else -EPS)


def _mf(b, c, e, x):
    return c * math.atan(b * x - e * (b * x - math.atan(b * x)))


def reference(t: dict, fz, kappa, alpha, gamma, mu=1.0, mf52=False):
    """Fx, Fy, Mz from the file's coefficients ``t`` (name -> value), term by term as
    docs/model.md writes them: no folding, no shortcuts, library atan/sin/tan."""
    g = lambda name: t[name]  # noqa: E731
    fz0 = g("FNOMIN") * g("LFZO")
    dfz = (fz - fz0) / fz0
    dpi = t["DPI"]
    gs = math.sin(gamma)
    ta = math.tan(alpha)
    lmux, lmuy = g("LMUX") * mu, g("LMUY") * mu
    lmux_d = 10.0 * lmux / (1.0 + 9.0 * lmux)
    lmuy_d = 10.0 * lmuy / (1.0 + 9.0 * lmuy)
    # pure longitudinal
    shx = (g("PHX1") + g("PHX2") * dfz) * g("LHX")
    svx = fz * (g("PVX1") + g("PVX2") * dfz) * g("LVX") * lmux_d
    kx = kappa + shx
    cx = g("PCX1") * g("LCX")
    mux = (
        (g("PDX1") + g("PDX2") * dfz)
        * (1 + g("PPX3") * dpi + g("PPX4") * dpi**2)
        * (1 - g("PDX3") * gamma**2)
    )
    dx = mux * lmux * fz
    ex = min((g("PEX1") + g("PEX2") * dfz + g("PEX3") * dfz**2) * (1 - g("PEX4") * _sgn(kx)) * g("LEX"), 1.0)
    kxk = (
        fz
        * (g("PKX1") + g("PKX2") * dfz)
        * math.exp(g("PKX3") * dfz)
        * (1 + g("PPX1") * dpi + g("PPX2") * dpi**2)
    )
    kxk *= g("LKX")
    bx = kxk / (cx * dx + EPS)
    fx0 = dx * math.sin(_mf(bx, cx, ex, kx)) + svx

    # pure lateral
    def lateral(gs):
        muy = (
            (g("PDY1") + g("PDY2") * dfz)
            * (1 + g("PPY3") * dpi + g("PPY4") * dpi**2)
            * (1 - g("PDY3") * gs**2)
            * lmuy
        )
        svyg = fz * (g("PVY3") + g("PVY4") * dfz) * gs * g("LKYC") * lmuy_d
        svy = fz * (g("PVY1") + g("PVY2") * dfz) * g("LVY") * lmuy_d + svyg
        if mf52:
            kya = (
                g("PKY1") * fz0 * math.sin(2 * math.atan(fz / (g("PKY2") * fz0))) * (1 - g("PKY3") * abs(gs))
            )
            kya *= g("LKY")
            shy = (g("PHY1") + g("PHY2") * dfz) * g("LHY") + g("PHY3") * gs * g("LKYC")
            ey_camber = 0.0
        else:
            load = fz / ((g("PKY2") + g("PKY5") * gs**2) * (1 + g("PPY2") * dpi) * fz0)
            kya = g("PKY1") * fz0 * (1 + g("PPY1") * dpi) * (1 - g("PKY3") * abs(gs))
            kya *= math.sin(g("PKY4") * math.atan(load)) * g("LKY")
            kyg0 = fz * (g("PKY6") + g("PKY7") * dfz) * (1 + g("PPY5") * dpi) * g("LKYC")
            shy = (g("PHY1") + g("PHY2") * dfz) * g("LHY") + (kyg0 * gs - svyg) / _eps(kya)
            ey_camber = g("PEY5") * gs**2
        ay = ta + shy
        dy = muy * fz
        ey = (
            (g("PEY1") + g("PEY2") * dfz)
            * (1 + ey_camber - (g("PEY3") + g("PEY4") * gs) * _sgn(ay))
            * g("LEY")
        )
        ey = min(ey, 1.0)
        cy = g("PCY1") * g("LCY")
        by = kya / _eps(cy * dy)
        return dy * math.sin(_mf(by, cy, ey, ay)) + svy, muy, kya, by, cy, shy, svy

    fy0, muy, kya, by, cy, shy, svy = lateral(gs)

    # combined slip
    def weight(b, c, e, x):
        return math.cos(_mf(b, c, e, x))

    bxa = (g("RBX1") + g("RBX3") * gs**2) * math.cos(math.atan(g("RBX2") * kappa)) * g("LXAL")
    exa = min(g("REX1") + g("REX2") * dfz, 1.0)
    gxa = weight(bxa, g("RCX1"), exa, ta + g("RHX1")) / weight(bxa, g("RCX1"), exa, g("RHX1"))
    fx = gxa * fx0
    shyk = g("RHY1") + g("RHY2") * dfz
    byk = (g("RBY1") + g("RBY4") * gs**2) * math.cos(math.atan(g("RBY2") * (ta - g("RBY3")))) * g("LYKA")
    eyk = min(g("REY1") + g("REY2") * dfz, 1.0)
    gyk = weight(byk, g("RCY1"), eyk, kappa + shyk) / weight(byk, g("RCY1"), eyk, shyk)
    dvyk = muy * fz * (g("RVY1") + g("RVY2") * dfz + g("RVY3") * gs) * math.cos(math.atan(g("RVY4") * ta))
    svyk = dvyk * math.sin(g("RVY5") * math.atan(g("RVY6") * kappa)) * g("LVYKA")
    fy = gyk * fy0 + svyk

    # aligning torque
    fy_prime = gyk * lateral(0.0)[0]
    r0 = g("UNLOADED_RADIUS")
    cos_a = math.cos(alpha)
    sht = g("QHZ1") + g("QHZ2") * dfz + (g("QHZ3") + g("QHZ4") * dfz) * gs
    kya_e = _eps(kya)
    at = ta + sht
    ar = ta + shy + svy / kya_e
    bt = (g("QBZ1") + g("QBZ2") * dfz + g("QBZ3") * dfz**2) * (1 + g("QBZ4") * gs + g("QBZ5") * abs(gs))
    bt *= g("LKY") / lmuy
    ct = g("QCZ1")
    dt = fz * (r0 / g("FNOMIN")) * (g("QDZ1") + g("QDZ2") * dfz) * (1 - g("PPZ1") * dpi) * g("LTR")
    dt *= 1 + g("QDZ3") * abs(gs) + g("QDZ4") * gs**2
    et = (g("QEZ1") + g("QEZ2") * dfz + g("QEZ3") * dfz**2) * (
        1 + (g("QEZ4") + g("QEZ5") * gs) * (2 / math.pi) * math.atan(bt * ct * at)
    )
    et = min(et, 1.0)
    br = g("QBZ9") * g("LKY") / lmuy + g("QBZ10") * by * cy
    dr = (g("QDZ6") + g("QDZ7") * dfz) * g("LRES")
    dr += (
        ((g("QDZ8") + g("QDZ9") * dfz) * (1 + g("PPZ2") * dpi) + (g("QDZ10") + g("QDZ11") * dfz) * abs(gs))
        * gs
        * g("LKZC")
    )
    dr *= fz * r0 * lmuy * cos_a
    k2 = (kxk / kya_e * kappa) ** 2
    at_eq = math.atan(math.sqrt(math.tan(at) ** 2 + k2)) * _sgn(at)
    ar_eq = math.atan(math.sqrt(math.tan(ar) ** 2 + k2)) * _sgn(ar)
    t_trail = dt * math.cos(_mf(bt, ct, et, at_eq)) * cos_a
    mzr = dr * math.cos(math.atan(br * ar_eq))
    s = r0 * (g("SSZ1") + g("SSZ2") * fy / fz0 + (g("SSZ3") + g("SSZ4") * dfz) * gs) * g("LS")
    return fx, fy, -t_trail * fy_prime + mzr + s * fx


def _coefficients(block):
    names = [n for n in dir(mf61) if n.isupper() and isinstance(getattr(mf61, n), int)]
    return {n: float(block[getattr(mf61, n)]) for n in names if getattr(mf61, n) < mf61.N_FILE}


LOADS = (800.0, 2500.0, 4000.0, 6500.0, 9500.0)
KAPPAS = (-0.4, -0.08, -0.01, 0.0, 0.005, 0.03, 0.12, 0.5)
ALPHAS = (-0.5, -0.12, -0.02, 0.0, 0.004, 0.05, 0.2, 0.45)
GAMMAS = (-0.08, 0.0, 0.03, 0.1)


def _edited(text: str, **values: float) -> str:
    lines = []
    for line in text.splitlines():
        name = line.split("=")[0].strip()
        lines.append(f"{name} = {values.pop(name)}" if name in values else line)
    assert not values, f"not in the file: {values}"
    return "\n".join(lines) + "\n"


VARIANTS = {
    "every term": {},
    # the general branches: PKY4 != 2 (sin(PKY4 atan)), PKY5 (a camber-dependent divisor), PEX3
    "PKY4 PKY5 PEX3": {"PKY4": 1.7, "PKY5": 0.3, "PEX3": 0.1},
    # the shortcuts: E = 0 and C = 1 in the weights, no shifts, no kappa-induced side force
    "shortcuts": {
        "REX1": 0.0, "REX2": 0.0, "RCX1": 1.0, "RHX1": 0.0, "REY1": 0.0, "REY2": 0.0, "RCY1": 1.0,
        "RHY1": 0.0, "RHY2": 0.0, "RVY1": 0.0, "RVY2": 0.0, "RVY3": 0.0, "PKX3": 0.0, "PEX1": 0.0,
        "PEX2": 0.0,
    },
    "MF 5.2": {"FITTYP": 6},
}  # fmt: skip


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("pressure", [220000.0, 180000.0, 260000.0])
def test_kernel_matches_the_straightforward_evaluation(tmp_path, variant, pressure):
    path = tmp_path / "tire.tir"
    path.write_text(_edited(SAMPLE.read_text(), **VARIANTS[variant]))
    block = mf61.pack_coefficients(tir.read_tir(path), pressure=pressure)
    coefficients = _coefficients(block)
    grid = np.array(list(itertools.product(LOADS, KAPPAS, ALPHAS, GAMMAS)))
    for mu in (1.0, 0.7):
        out = mf61.evaluate(block, grid[:, 0], grid[:, 1], grid[:, 2], grid[:, 3], friction=mu)
        ref = np.array([reference(coefficients, *row, mu=mu, mf52=variant == "MF 5.2") for row in grid])
        # relative 1e-12, and an absolute floor of 1e-12 of the load (N; N m per m of radius)
        # where a force crosses zero
        floor = 1e-12 * grid[:, 0]
        for j in range(3):
            np.testing.assert_array_less(np.abs(out[:, j] - ref[:, j]), 1e-12 * np.abs(ref[:, j]) + floor)


def test_a_hand_edited_block_is_derived_again():
    """evaluate() recomputes the derived slots: editing a file slot takes effect."""
    block = mf61.pack_coefficients(tir.read_tir(SAMPLE))
    edited = block.copy()
    edited[mf61.PDY1] *= 2.0
    base = mf61.evaluate(block, 4000.0, 0.0, 0.3)[0, 1]
    assert mf61.evaluate(edited, 4000.0, 0.0, 0.3)[0, 1] != pytest.approx(base, rel=1e-3)
    assert edited[mf61.D_MUY0] == block[mf61.D_MUY0]  # the caller's copy is untouched


def test_small_argument_series_match_the_library_within_their_bounds():
    """The kernel's series for small arguments (the normalisers' atan and cos, the inclination's
    and slip angle's sine, the exp of K_x kappa) agree with the math module to a few units in the
    last place inside their bounds, and the exp falls back to the library beyond."""
    cases = (
        (mf61._atan_small, math.atan, mf61._SMALL_ATAN),
        (mf61._cos_small, math.cos, mf61._SMALL_COS),
        (mf61._sin_small, math.sin, mf61._SMALL_SIN),
        (mf61._exp, math.exp, mf61._SMALL_EXP),
    )
    for series, library, bound in cases:
        for x in np.linspace(-bound, bound, 4001)[1:-1]:
            exact = library(x)
            assert abs(series(x) - exact) <= 4e-16 * abs(exact) + 1e-300, (series, x)
    for x in (-3.0, -0.6, 0.6, 2.0):
        assert mf61._exp(x) == pytest.approx(math.exp(x), rel=1e-15)


@pytest.mark.parametrize("shift", [0.002, -0.004, 0.009, 0.05, -0.3])
def test_the_normalisers_series_path_is_the_general_weight(shift):
    """_weight_of_shift (series when B S_H is small) against _weight (the kernel's atan/sine) on
    both sides of the series' bounds, for curvatures E that move the inner argument."""
    for b in (0.5, 9.0, 12.0, 40.0):
        for c in (0.9, 1.0, 1.05, 1.3):
            for e in (-3.0, -0.2, 0.0, 0.4, 1.0):
                general = mf61._weight(b, c, e, shift)
                assert mf61._weight_of_shift(b, c, e, shift) == pytest.approx(general, rel=1e-15, abs=0.0)
