"""Observability: gramians against analytic ones, unobserved states, Table 3.1, sensors,
and the Lyapunov certificate."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import example, given, settings
from hypothesis import strategies as st

from rollover.analysis.lyapunov import RollCoefficients, certified_range, search, sides
from rollover.analysis.observability import (
    empirical_gramian,
    gramian,
    linearize,
    modes,
    normalised,
    observability_matrix,
)
from rollover.standards.procedures import build
from rollover.units import KMH


def _stable_system(seed: int, n: int = 4, p: int = 2):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.5) * np.eye(n)  # shift into the left half-plane
    return a, rng.normal(size=(p, n))


def _linear_outputs(a, c, dt, samples):
    step = sla.expm(a * dt)

    def run(x0):
        x, out = np.array(x0, dtype=float), []
        for _ in range(samples):
            out.append(c @ x)
            x = step @ x
        return np.array(out)

    return run


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_empirical_gramian_equals_the_analytic_one_on_linear_systems(seed):
    a, c = _stable_system(seed)
    horizon, dt = 4.0, 2e-3
    samples = int(round(horizon / dt)) + 1
    w_emp = empirical_gramian(_linear_outputs(a, c, dt, samples), np.zeros(4), np.full(4, 0.3), dt)
    w_ana = gramian(a, c, horizon)
    np.testing.assert_allclose(w_emp, w_ana, rtol=1e-6, atol=1e-9 * np.abs(w_ana).max())


def test_finite_gramian_tends_to_the_lyapunov_solution():
    a, c = _stable_system(3)
    w_inf = gramian(a, c)
    np.testing.assert_allclose(a.T @ w_inf + w_inf @ a, -c.T @ c, atol=1e-10)
    np.testing.assert_allclose(gramian(a, c, 200.0), w_inf, rtol=1e-8)


def test_gramian_of_a_stiff_system_does_not_overflow():
    a = np.diag([-1.0, -500.0, -2000.0])
    c = np.ones((1, 3))
    w = gramian(a, c, 2.0)
    d = np.diag(a)
    exact = (1 - np.exp(2 * d * 2.0)) / (-2 * d)  # int_0^T e^(2 d t) dt
    np.testing.assert_allclose(np.diag(w), exact, rtol=1e-9)


def test_a_state_no_output_sees_has_a_zero_eigenvalue():
    """Two decoupled subsystems, only the first measured: the second's mode has zero energy
    and the observability matrix loses rank by one."""
    a = np.array([[-1.0, 2.0, 0.0], [-2.0, -1.0, 0.0], [0.0, 0.0, -0.5]])
    c = np.array([[1.0, 0.0, 0.0]])
    m = modes(gramian(a, c, 5.0), ["a", "b", "hidden"])
    assert m.values[-1] == pytest.approx(0.0, abs=1e-12)
    assert abs(m.vectors[2, -1]) == pytest.approx(1.0)
    assert m.observable() == 2
    assert np.linalg.matrix_rank(observability_matrix(a, c)) == 2
    # the empirical gramian sees the same
    w = empirical_gramian(_linear_outputs(a, c, 1e-2, 501), np.zeros(3), np.full(3, 0.1), 1e-2)
    assert np.abs(w[2]).max() < 1e-12


def test_linearize_recovers_a_linear_system():
    a, c = _stable_system(4)
    a_hat, c_hat = linearize(lambda x: a @ x, lambda x: c @ x, np.ones(4))
    np.testing.assert_allclose(a_hat, a, atol=1e-7)
    np.testing.assert_allclose(c_hat, c, atol=1e-7)


def test_normalised_has_a_unit_diagonal():
    a, c = _stable_system(5)
    w = normalised(gramian(a, c, 1.0))
    np.testing.assert_allclose(np.diag(w), 1.0)
    assert np.all(np.abs(w) <= 1.0 + 1e-12)


def test_yaw_model_structure_of_tables_4_1_to_4_4(sedan):
    """Position is seen by neither output (zero modes); lateral acceleration leaves a mode
    that the speed measurement adds (thesis 4.3.1)."""
    from rollover.analysis.vehicle_observability import yaw_model_modes

    ay = yaw_model_modes(sedan, ["ay"])
    both = yaw_model_modes(sedan, ["ay", "vx"])
    for m in (ay, both):
        for name in ("x", "y"):
            i = m.names.index(name)
            assert np.abs(m.vectors[i, m.values < 1e-12 * m.values[0]]).max() == pytest.approx(1.0, abs=1e-6)
    # the speed sensor lifts the third mode by orders of magnitude
    assert both.values[2] > 10 * ay.values[2]


def test_table_3_1_pitch_matters_least_for_roll(sedan):
    """The thesis's conclusion: along a trajectory, pitch and pitch rate correlate least with
    roll among the body's motions."""
    from rollover.analysis.vehicle_observability import trajectory_gramian
    from rollover.models import full_car as FC

    man = build("sine-with-dwell", sedan, 80 * KMH)
    w = normalised(trajectory_gramian(sedan, man, 80 * KMH, None, points=6).total)
    roll = np.abs(w[:, FC.ROLL])
    assert roll[FC.ROLL] == pytest.approx(1.0)
    pitch = min(roll[FC.PITCH], roll[FC.PITCH_RATE])
    others = [roll[s] for s in (FC.YAW, FC.VY_ROAD, FC.ROLL_RATE, *range(FC.SPRING, FC.SPRING + 4))]
    assert pitch < min(others)


def test_sensor_bounds_order_as_information_must(sedan):
    """Adding sensors can only add information: a superset's bound is never worse."""
    from rollover.analysis.sensor_ranking import variance_bounds
    from rollover.analysis.vehicle_observability import trajectory_gramian

    man = build("sine-with-dwell", sedan, 80 * KMH)
    small = variance_bounds(trajectory_gramian(sedan, man, 80 * KMH, ["vx", "ay"], points=4))
    large = variance_bounds(trajectory_gramian(sedan, man, 80 * KMH, ["vx", "ay", "roll_rate"], points=4))
    assert large[0] <= small[0] * (1 + 1e-9) and large[1] <= small[1] * (1 + 1e-9)


def test_lyapunov_certificate_where_one_is_known():
    """Rajamani Table I: a certificate over 0-0.8 rad, as Fig. 9 claims; V decreases along
    simulated trajectories inside the certified region."""
    from rollover.models.roll_plane import RollPlaneParams

    coef = RollCoefficients.from_roll_plane(RollPlaneParams.table_i())
    cert = search(coef, 0.8)
    assert cert is not None and cert.p1 * cert.p2 > cert.p3**2
    phi = np.linspace(1e-3, 0.8, 400)
    s = sides(coef, cert.p1, cert.p2, cert.p3, phi)
    assert np.all(np.abs(s["C"]) < s["rhs"])
    # integrate (19) from the edge of the region: V never increases
    x = np.array([0.95 * cert.region, 0.0])

    def f(x):
        return np.array([x[1], -coef.a * math.sin(x[0]) - coef.b * x[1] * math.cos(x[0])])

    def v(x):
        return cert.p1 * x[0] ** 2 + cert.p2 * x[1] ** 2 + 2 * cert.p3 * x[0] * x[1]

    h, last = 1e-3, v(x)
    for _ in range(20000):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        assert v(x) <= last + 1e-12
        last = v(x)
    assert abs(x[0]) < 0.05


def test_no_certificate_when_the_roll_dynamics_are_unstable():
    assert search(RollCoefficients(a=-0.5, b=1.0), 0.3) is None
    assert certified_range(RollCoefficients(a=0.0, b=1.0)) is None


@settings(max_examples=25, deadline=None)
@given(st.floats(0.5, 80.0), st.floats(0.2, 10.0), st.floats(0.05, 1.4))
@example(27.3125, 3.8515625, 1.142578125)  # held on the search grid, failed between its points
def test_any_found_certificate_satisfies_the_corrected_inequality(a, b, strip):
    coef = RollCoefficients(a, b)
    cert = search(coef, strip, n_phi=100, n_p3=100)
    if cert is None:
        return
    phi = np.linspace(strip / 1000, strip, 1000)
    s = sides(coef, cert.p1, cert.p2, cert.p3, phi)
    assert cert.p1 * cert.p2 > cert.p3**2
    assert np.all(s["A"] > 0) and np.all(s["B"] > 0)
    assert np.all(np.abs(s["C"]) <= s["rhs"] * (1 + 1e-6))


@pytest.mark.parametrize(
    "args,message",
    [
        (["observability", "--outputs", "speed"], "unknown output"),
        (["observability", "--model", "full", "--outputs", ""], "at least one output"),
        (["lyapunov", "--strip", "120"], "strip"),
        (["lyapunov", "--vehicle", "no_such_car"], "no_such_car"),
    ],
)
def test_analysis_commands_name_bad_input(args, message):
    from click.testing import CliRunner

    from rollover.cli import main

    result = CliRunner().invoke(main, args)
    assert result.exit_code != 0
    assert message in result.output and "Traceback" not in result.output


def test_infinite_gramian_refuses_an_unstable_system():
    with pytest.raises(ValueError, match="stable"):
        gramian(np.array([[0.1]]), np.array([[1.0]]))
    with pytest.raises(ValueError, match="horizon"):
        gramian(np.array([[-1.0]]), np.array([[1.0]]), horizon=-1.0)


def test_the_ranking_simulates_each_perturbed_run_once_and_ranks_as_each_set_alone(sedan, monkeypatch):
    """The sensor ranking shares one maneuver's perturbed runs between its sets (they do not
    depend on the channels): every set's bounds are exactly those of its own gramian, and the
    runs are simulated once (2 x 21 states x 2 points), not once a set."""
    import rollover.analysis.sensor_ranking as SR
    import rollover.analysis.vehicle_observability as VO

    man = build("step", sedan, 60 * KMH)
    sets = {"a": ("vx", "ay"), "b": ("ay", "roll_rate"), "c": ("roll_rate", "tilt")}
    options = {"points": 2, "window": 0.05}
    alone = {
        name: SR.variance_bounds(VO.trajectory_gramian(sedan, man, 60 * KMH, ch, **options))
        for name, ch in sets.items()
    }
    calls = []
    real = VO.full_car_fixed

    def counted(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(VO, "full_car_fixed", counted)
    ranking = SR.rank_sensor_sets(sedan, [(man, 60 * KMH)], sets, **options)
    assert len(calls) == 2 * VO.FC.N_STATES * options["points"]
    for row in ranking:
        roll, ltr = alone[row["name"]]
        assert row["roll_bound_deg"] == float(np.mean([roll])) / (math.pi / 180) and row["ltr_bound"] == ltr
    with pytest.raises(TypeError, match="unexpected options: windw"):
        SR.rank_sensor_sets(sedan, [(man, 60 * KMH)], sets, windw=0.05)
