"""The MF 6.1 tire: against an independent implementation, and its properties."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover.physics import mf61
from rollover.physics import params as P
from rollover.physics.tire import corner_tire_forces, tire_forces_mu
from rollover.vehicle import tir

DATA = Path(__file__).parent / "data" / "tires"
SAMPLE = DATA / "sample_mf61.tir"


@pytest.fixture(scope="module")
def sample():
    return tir.read_tir(SAMPLE)


def _reference_rows():
    with (DATA / "sample_mf61_reference.csv").open() as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(lines)]


def test_forces_match_the_reference_implementation(sample):
    rows = _reference_rows()
    assert len(rows) == 108
    for pressure in sorted({r["pressure_pa"] for r in rows}):
        block = mf61.pack_coefficients(sample, pressure=pressure)
        sel = [r for r in rows if r["pressure_pa"] == pressure]
        cols = {k: np.array([r[k] for r in sel]) for k in sel[0]}
        out = mf61.evaluate(
            block, cols["fz_n"], cols["slip_ratio"], cols["slip_angle_rad"], cols["inclination_rad"]
        )
        # Fx and Fy: the same equations, to the reference's 10 printed digits
        np.testing.assert_allclose(out[:, 0], cols["fx_n"], rtol=1e-8, atol=1e-6)
        np.testing.assert_allclose(out[:, 1], cols["fy_n"], rtol=1e-8, atol=1e-6)
        # Mz without camber: within 0.02 N m (the reference multiplies the residual torque
        # by cos'(alpha) twice, Pacejka's (4.E36) once: 2 N m x (1 - cos 0.1) = 0.01 N m)
        flat = cols["inclination_rad"] == 0.0
        np.testing.assert_allclose(out[flat, 2], cols["mz_nm"][flat], atol=0.02)
        # Mz with camber and no longitudinal slip: the same bound
        cam = ~flat & (cols["slip_ratio"] == 0.0)
        np.testing.assert_allclose(out[cam, 2], cols["mz_nm"][cam], atol=0.02)
        # with camber and longitudinal slip the reference's equivalent slip angles use
        # the cornering stiffness at zero camber (docs/tires.md): a few N m at most
        rest = ~flat & ~cam
        assert np.max(np.abs(out[rest, 2] - cols["mz_nm"][rest])) < 2.0


def _symmetric(sample) -> np.ndarray:
    """The sample tire without its asymmetric terms (shifts, PEX4, PEY3, QEZ4, the residual torque QDZ6-7)."""
    block = mf61.pack_coefficients(sample).copy()
    for name in (
        "PHX1 PHX2 PVX1 PVX2 PEX4 PHY1 PHY2 PVY1 PVY2 PEY3 RHX1 RHY1 RHY2 RVY1 RVY2 RVY3 RBY3"
        " QHZ1 QHZ2 SSZ1 SSZ2 QDZ6 QDZ7 QEZ4"
    ).split():
        block[getattr(mf61, name)] = 0.0
    return block


@settings(max_examples=40, deadline=None)
@given(
    fz=st.floats(500.0, 9000.0),
    alpha=st.floats(-0.6, 0.6),
    kappa=st.floats(-0.5, 0.5),
)
def test_odd_symmetry_at_zero_camber(sample, fz, alpha, kappa):
    block = _symmetric(sample)
    plus = mf61.evaluate(block, fz, kappa, alpha, 0.0)[0]
    minus_alpha = mf61.evaluate(block, fz, kappa, -alpha, 0.0)[0]
    minus_kappa = mf61.evaluate(block, fz, -kappa, alpha, 0.0)[0]
    scale = fz
    # Fy and Mz odd in the slip angle, Fx even in it; Fx odd in the slip ratio
    assert minus_alpha[1] == pytest.approx(-plus[1], abs=1e-9 * scale)
    assert minus_alpha[2] == pytest.approx(-plus[2], abs=1e-9 * scale)
    assert minus_alpha[0] == pytest.approx(plus[0], abs=1e-9 * scale)
    assert minus_kappa[0] == pytest.approx(-plus[0], abs=1e-9 * scale)


@pytest.mark.parametrize("fz", [1500.0, 4000.0, 8000.0])
def test_peak_forces_follow_the_load_dependent_friction(sample, fz):
    block = _symmetric(sample)
    fz0 = block[mf61.FNOMIN]
    dfz = (fz - fz0) / fz0
    alphas = np.linspace(0.0, 0.6, 6001)
    peak_y = np.max(np.abs(mf61.evaluate(block, fz, 0.0, alphas)[:, 1]))
    assert peak_y == pytest.approx((block[mf61.PDY1] + block[mf61.PDY2] * dfz) * fz, rel=1e-6)
    kappas = np.linspace(0.0, 0.6, 6001)
    peak_x = np.max(mf61.evaluate(block, fz, kappas, 0.0)[:, 0])
    assert peak_x == pytest.approx((block[mf61.PDX1] + block[mf61.PDX2] * dfz) * fz, rel=1e-6)
    # the peak friction falls with load (PDY2 < 0): load transfer costs an axle grip
    assert block[mf61.PDY2] < 0.0


@pytest.mark.parametrize("fz", [2000.0, 4000.0, 7000.0])
def test_slip_stiffnesses_are_the_closed_forms(sample, fz):
    block = _symmetric(sample)
    fz0 = block[mf61.FNOMIN]
    dfz = (fz - fz0) / fz0
    h = 1e-6
    ky = (mf61.evaluate(block, fz, 0.0, h)[0, 1] - mf61.evaluate(block, fz, 0.0, -h)[0, 1]) / (2 * h)
    expected = block[mf61.PKY1] * fz0 * math.sin(block[mf61.PKY4] * math.atan(fz / (block[mf61.PKY2] * fz0)))
    assert ky == pytest.approx(expected, rel=1e-6)
    kx = (mf61.evaluate(block, fz, h, 0.0)[0, 0] - mf61.evaluate(block, fz, -h, 0.0)[0, 0]) / (2 * h)
    expected = fz * (block[mf61.PKX1] + block[mf61.PKX2] * dfz) * math.exp(block[mf61.PKX3] * dfz)
    assert kx == pytest.approx(expected, rel=1e-6)


def test_inflation_pressure_moves_the_cornering_stiffness(sample):
    fz = (
        4000.0  # the nominal load: K_y alpha = PKY1 Fz0 (1 + PPY1 dpi) sin(2 atan(1 / (PKY2 (1 + PPY2 dpi))))
    )
    h = 1e-6
    nominal = _symmetric(sample)
    low = nominal.copy()
    dpi = (180000.0 - 220000.0) / 220000.0
    low[mf61.DPI] = dpi
    assert mf61.pack_coefficients(sample, pressure=180000.0)[mf61.DPI] == pytest.approx(dpi)

    def ky(block):
        return (mf61.evaluate(block, fz, 0.0, h)[0, 1] - mf61.evaluate(block, fz, 0.0, -h)[0, 1]) / (2 * h)

    num = (1 + low[mf61.PPY1] * dpi) * math.sin(
        2 * math.atan(1 / (low[mf61.PKY2] * (1 + low[mf61.PPY2] * dpi)))
    )
    den = math.sin(2 * math.atan(1 / nominal[mf61.PKY2]))
    assert ky(low) / ky(nominal) == pytest.approx(num / den, rel=1e-6)


@pytest.mark.parametrize("fz", [2000.0, 4000.0, 7000.0])
def test_pneumatic_trail_is_normalised_by_the_files_nominal_load(sample, fz):
    """Two files with the same F'z0 = FNOMIN LFZO are the same tire in force, but MF-Tyre's
    trail Dt0 = Fz (R0 / FNOMIN)(QDZ1 + QDZ2 dfz)... is normalised by FNOMIN itself (MFeval,
    matching TNO's solver, multiplies t by LFZO): t scales by the ratio of the FNOMINs."""
    rated = _symmetric(sample)  # FNOMIN 4000 N, LFZO 1
    for name in "QDZ6 QDZ7 QDZ8 QDZ9 QDZ10 QDZ11 SSZ1 SSZ2 SSZ3 SSZ4 QHZ3 QHZ4".split():
        rated[getattr(mf61, name)] = 0.0  # no residual torque, no Fx arm: Mz = -t Fy
    scaled = rated.copy()
    scaled[mf61.FNOMIN] = 5000.0
    scaled[mf61.LFZO] = rated[mf61.FNOMIN] / 5000.0  # the same F'z0 = 4000 N
    for alpha in (0.01, 0.05, -0.12):
        a = mf61.evaluate(rated, fz, 0.0, alpha)[0]
        b = mf61.evaluate(scaled, fz, 0.0, alpha)[0]
        np.testing.assert_allclose(b[:2], a[:2], rtol=1e-13)  # Fx, Fy: the same tire
        trail_rated, trail_scaled = -a[2] / a[1], -b[2] / b[1]
        assert trail_rated > 0.0
        assert trail_scaled / trail_rated == pytest.approx(4000.0 / 5000.0, rel=1e-12)


def test_road_friction_scales_the_peak_not_the_stiffness(sample):
    block = _symmetric(sample)
    alphas = np.linspace(0.0, 0.6, 3001)
    dry = mf61.evaluate(block, 4000.0, 0.0, alphas)[:, 1]
    wet = mf61.evaluate(block, 4000.0, 0.0, alphas, friction=0.5)[:, 1]
    assert np.max(np.abs(wet)) == pytest.approx(0.5 * np.max(np.abs(dry)), rel=1e-6)
    assert wet[1] / dry[1] == pytest.approx(1.0, rel=1e-3)


def test_lifted_tire_makes_no_force(sample):
    block = mf61.pack_coefficients(sample)
    np.testing.assert_array_equal(mf61.evaluate(block, [0.0, -10.0], 0.1, 0.1, 0.01), 0.0)


def test_corner_dispatch_uses_each_axles_tire(tmp_path, sample):
    from rollover import load_vehicle

    base = load_vehicle("tall_suv")
    v = base.with_changes(tire={"model": "mf61", "file": str(SAMPLE)})
    p = P.pack(v)
    assert p[P.TIRE_MODEL_FRONT] == 1.0 and p[P.TIRE_MODEL_REAR] == 1.0
    block = mf61.pack_coefficients(sample)
    np.testing.assert_array_equal(p[P.MF_FRONT : P.MF_FRONT + mf61.N_COEFFICIENTS], block)
    # thesis signs in, ISO signs for the block: slip angle and camber flip
    fa, fb = corner_tire_forces(p, True, 5000.0, 0.02, 0.05, 0.01, 1.0)
    ref = mf61.evaluate(block, 5000.0, 0.02, -0.05, -0.01)[0]
    assert (fa, fb) == pytest.approx((ref[0], ref[1]), rel=1e-12)
    assert fb > 0.0  # a positive thesis slip angle pushes left, as the thesis tire does
    # a thesis-tire vehicle: the dispatch is the thesis tire, bit for bit
    q = P.pack(base)
    assert q[P.TIRE_MODEL_FRONT] == 0.0
    assert corner_tire_forces(q, False, 5000.0, 0.02, 0.05, 0.01, 0.8) == tire_forces_mu(
        q, 5000.0, 0.02, 0.05, 0.01, 0.8
    )
    # front and rear may differ: a rear file with twice the lateral friction
    rear = tmp_path / "rear.tir"
    rear.write_text(SAMPLE.read_text().replace("PDY1                     = 1.05", "PDY1 = 2.1"))
    w = base.with_changes(tire={"model": "mf61", "file": str(SAMPLE), "file_rear": str(rear)})
    pw = P.pack(w)
    assert pw[P.MF_REAR + mf61.PDY1] == 2.1 and pw[P.MF_FRONT + mf61.PDY1] == 1.05


def test_fishhook_lift_on_the_fitted_mf61_tire_is_within_0_1_s_of_the_thesis_tire(tmp_path):
    from rollover import load_vehicle, reference_steer_angle, simulate
    from rollover.maneuvers import standard as M
    from rollover.units import MPH
    from rollover.vehicle.tire_fit import fit_mf61_to_thesis

    thesis = load_vehicle("tall_suv")
    path = tmp_path / "fit.tir"
    path.write_text(fit_mf61_to_thesis(thesis))
    mf = thesis.with_changes(tire={"model": "mf61", "file": str(path)})
    man = M.fishhook(6.5 * reference_steer_angle(thesis))
    lift = [simulate(v, man, speed=50 * MPH).events["two_wheel_lift"] for v in (thesis, mf)]
    assert None not in lift
    assert abs(lift[1] - lift[0]) < 0.1
