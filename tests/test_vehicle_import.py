"""CommonRoad vehicle parameter files and .tir tires into our vehicle TOML."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from rollover import load_vehicle, simulate
from rollover.cli import main
from rollover.maneuvers import standard as M
from rollover.units import DEG, GRAVITY
from rollover.vehicle.importer import from_commonroad, with_tir
from rollover.vehicle.record import VehicleError

pytest.importorskip("vehiclemodels")  # commonroad-vehicle-models, a test-only dependency
from vehiclemodels.vehicle_parameters import setup_vehicle_parameters  # noqa: E402

FOLDER = Path(str(resources.files("vehiclemodels") / "parameters"))
SAMPLE_TIR = Path(__file__).parent / "data" / "tires" / "sample_mf61.tir"
# CommonRoad's multibody model, vehicle 2 at 20 m/s: 8.92 deg/g integrated over a ramp steer
# (minutes of LSODA, recorded); its solved steady turns give 8.91 (python
# benchmarks/commonroad_roll.py; tests/test_commonroad_consistency.py compares them live)
COMMONROAD_MB_ROLL_GRADIENT_DEG_PER_G = 8.92


@pytest.mark.parametrize("n", [1, 2, 3])
def test_commonroad_vehicles_map_every_parameter_we_have(n):
    imported = from_commonroad(FOLDER / f"parameters_vehicle{n}.yaml")
    v, cr = imported.vehicle, setup_vehicle_parameters(vehicle_id=n)
    assert v.body.mass == cr.m and v.body.sprung_mass == cr.m_s
    assert v.body.unsprung_mass_front == pytest.approx(cr.m_uf / 2)
    assert (v.body.track_front, v.body.track_rear) == (cr.T_f, cr.T_r)
    # the multibody model's own mass layout: sprung CG at h_s, axles at the wheel centres
    m_u = cr.m_uf + cr.m_ur
    assert v.body.cg_height == pytest.approx((cr.m_s * cr.h_s + m_u * cr.R_w) / cr.m, rel=1e-12)
    # the multibody model's weight arm: its sprung mass about the roll axis at the ground
    # (h_raf = h_rar = 0), less its suspension forces' lateral components at the wheel centres
    assert v.body.mount_below_cg == pytest.approx(cr.m_s * (cr.h_s - cr.R_w) / cr.m, rel=1e-12)
    # the static axle loads of init_mb, m_s g b / (a + b) + m_uf g, per unit g (CommonRoad's
    # g is 9.81); 1e-6: the files' m differs from m_s + m_uf + m_ur by up to 5e-7
    front = 2 * v.static_loads[0] / GRAVITY
    assert front == pytest.approx(cr.m_s * cr.b / (cr.a + cr.b) + cr.m_uf, rel=1e-6)
    assert v.tire.lateral_compliance == cr.K_lt
    assert v.suspension.spring_front == (cr.K_sf, 0.0, 0.0)
    # anti-roll bar: |K_ts| N m/rad of roll as a bar rate k with k T^2 = |K_ts|
    assert v.suspension.anti_roll_front * cr.T_f**2 == pytest.approx(abs(cr.K_tsf))
    assert v.tire.radius == cr.R_w and v.tire.vertical_stiffness == cr.K_zt
    # the pure-slip Magic Formula carried exactly: B C D = |p_ky1| Fz
    fz = 3000.0
    bcd = v.tire.lateral_b[0] * v.tire.lateral_c[0] * v.tire.lateral_d[1] * fz
    assert bcd == pytest.approx(abs(cr.tire.p_ky1) * fz)
    sources = dict(v.sources)
    assert sources["body.mass"] == "commonroad m"
    assert "steering.ratio" in sources  # a default, said so
    for name in ("l", "w", "K_ras", "I_xz_s", "tire.r_bx1", "longitudinal.v_max", "h_cg"):
        assert name in imported.not_carried, name
        assert imported.not_carried[name]
    # carried, exactly: the roll axis at the ground, a zero tire term, the compliance
    for name in ("h_raf", "h_rar", "tire.p_dx3", "K_lt", "h_s"):
        assert name not in imported.not_carried, name
    assert cr.tire.p_dx3 == 0 and cr.h_raf == 0 and cr.h_rar == 0
    # mu_y = p_dy1 (1 - p_dy3 gamma^2) with p_dy3 < 0: the peak rises with camber
    assert cr.tire.p_dy3 < 0 and "raises the peak" in imported.not_carried["tire.p_dy3"]
    assert "relaxation" not in " ".join(imported.not_carried.values())


def test_commonroad_truck_with_trailer_is_refused_in_one_line(tmp_path):
    with pytest.raises(VehicleError, match="truck with a trailer") as err:
        from_commonroad(FOLDER / "parameters_vehicle4.yaml")
    assert "\n" not in str(err.value)
    out = tmp_path / "truck.toml"
    res = CliRunner().invoke(
        main,
        [
            "vehicle",
            "import",
            str(FOLDER / "parameters_vehicle4.yaml"),
            "--from",
            "commonroad",
            "--out",
            str(out),
        ],
    )
    assert res.exit_code != 0 and "Traceback" not in res.output and not out.exists()
    assert "truck with a trailer" in res.output and len(res.output.strip().splitlines()) == 1


def test_imported_vehicle_2_steady_roll_gradient_is_within_10_percent_of_commonroads_multibody_model():
    v = from_commonroad(FOLDER / "parameters_vehicle2.yaml").vehicle
    rate = 0.15 * DEG
    man = M.ramp_steer(rate * v.steering.ratio, start=1.0, maximum=30 * DEG * v.steering.ratio)
    t = simulate(v, man, speed=20.0, duration=12.0).table
    ay = (t["vx"] * t["yaw_rate"]).abs().to_numpy() / GRAVITY
    roll = t["roll"].abs().to_numpy()
    sel = (ay > 0.1) & (ay < 0.35)
    assert sel.sum() > 100
    slope = np.polyfit(ay[sel], np.degrees(roll[sel]), 1)[0]
    assert slope == pytest.approx(COMMONROAD_MB_ROLL_GRADIENT_DEG_PER_G, rel=0.10)


def test_tir_on_an_imported_vehicle(tmp_path):
    base = from_commonroad(FOLDER / "parameters_vehicle2.yaml").vehicle
    imported = with_tir(base, SAMPLE_TIR)
    v = imported.vehicle
    assert v.tire.model == "mf61" and v.tire.radius == 0.3135 and v.tire.nominal_load == 4000.0
    assert dict(v.sources)["tire.radius"] == "sample_mf61.tir UNLOADED_RADIUS"
    assert any("aligning torque" in k for k in imported.not_carried)
    bad = tmp_path / "bad.tir"
    bad.write_text("[A]\nPCX1 = x\n")
    with pytest.raises(VehicleError, match="neither a number"):
        with_tir(base, bad)


def test_cli_import_writes_a_vehicle_that_loads_with_its_sources(tmp_path):
    runner = CliRunner()
    tire = tmp_path / "tires" / "front.tir"
    tire.parent.mkdir()
    tire.write_text(SAMPLE_TIR.read_text())
    out = tmp_path / "cars" / "car.toml"
    out.parent.mkdir()
    src = str(FOLDER / "parameters_vehicle2.yaml")
    res = runner.invoke(
        main,
        ["vehicle", "import", src, "--from", "commonroad", "--out", str(out), "--tire", str(tire), "--json"],
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert {"field": "body.mass", "source": "commonroad m"} in doc["mapped"]
    assert any(r["parameter"] == "K_ras" for r in doc["not_carried"])
    assert 'file = "../tires/front.tir"' in out.read_text()
    v = load_vehicle(out)
    assert v.tire.model == "mf61" and Path(v.tire.file) == tire.resolve()
    show = runner.invoke(main, ["vehicle", "show", str(out)], terminal_width=200)
    assert show.exit_code == 0, show.output
    assert "commonroad m_s" in show.output and "rollover default" in show.output
    # a preset: every value from the preset's file or a default
    assert (
        "preset tall_suv" in runner.invoke(main, ["vehicle", "show", "tall_suv"], terminal_width=200).output
    )


def test_cli_import_errors_are_one_line(tmp_path):
    runner = CliRunner()
    bad = tmp_path / "bad.yaml"
    bad.write_text("m: [1, 2\n")
    res = runner.invoke(
        main, ["vehicle", "import", str(bad), "--from", "commonroad", "--out", str(tmp_path / "o.toml")]
    )
    assert res.exit_code != 0 and "Traceback" not in res.output
    assert "not valid YAML" in res.output
    missing = tmp_path / "m.yaml"
    missing.write_text("m: 1000.0\n")
    res = runner.invoke(
        main,
        [
            "vehicle",
            "import",
            str(missing),
            "--from",
            "commonroad",
            "--out",
            str(tmp_path / "o.toml"),
            "--tire-params",
            str(FOLDER / "parameters_tire.yaml"),
        ],
    )
    assert res.exit_code != 0 and "missing CommonRoad parameter" in res.output
