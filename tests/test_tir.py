"""The .tir reader: sections, units, comments, and one clear error for each malformed input."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover import load_vehicle
from rollover.vehicle import tir
from rollover.vehicle.record import VehicleError
from rollover.vehicle.tir import TirError, parse_tir

SAMPLE = Path(__file__).parent / "data" / "tires" / "sample_mf61.tir"
NAMES = st.sampled_from(tir.LONGITUDINAL + tir.LATERAL + tir.ALIGNING)
VALUES = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


def test_sample_file_sections_and_values():
    t = tir.read_tir(SAMPLE)
    assert t.fittyp == 61
    assert {"MDI_HEADER", "UNITS", "MODEL", "VERTICAL", "LATERAL_COEFFICIENTS"} <= set(t.sections)
    assert t.value("FNOMIN") == 4000.0
    assert t.value("PKY1") == -18.0
    assert t.sections["MODEL"]["TYRESIDE"] == "LEFT"
    assert t.units["LENGTH"] == "meter"
    tir.check_magic_formula(t)


@settings(max_examples=60, deadline=None)
@given(entries=st.dictionaries(NAMES, VALUES, min_size=1, max_size=12), comment=st.sampled_from(["$", "!"]))
def test_written_values_read_back(entries, comment):
    lines = [f"{comment} generated", "[LATERAL_COEFFICIENTS]"]
    for name, value in entries.items():
        lines.append(f"{name} = {value!r}   {comment} note")
    t = parse_tir("\n".join(lines) + "\n")
    for name, value in entries.items():
        assert t.value(name) == value


@pytest.mark.parametrize(
    ("unit_line", "name", "raw", "si"),
    [
        ("LENGTH = 'mm'", "UNLOADED_RADIUS", 313.5, 0.3135),
        ("FORCE = 'kN'", "FNOMIN", 4.0, 4000.0),
        ("PRESSURE = 'bar'", "NOMPRES", 2.2, 220000.0),
        ("PRESSURE = 'psi'", "INFLPRES", 32.0, 220632.2333813),
    ],
)
def test_units_block_converts_to_si(unit_line, name, raw, si):
    t = parse_tir(f"[UNITS]\n{unit_line}\n[DATA]\n{name} = {raw}\n")
    assert t.value(name) == pytest.approx(si, rel=1e-12)


def test_stiffness_converts_with_force_and_length():
    t = parse_tir("[UNITS]\nFORCE = 'kN'\nLENGTH = 'mm'\n[VERTICAL]\nVERTICAL_STIFFNESS = 0.2\n")
    assert t.value("VERTICAL_STIFFNESS") == pytest.approx(200000.0)


def test_a_section_opened_twice_merges():
    """Some published files open [MODEL] twice (the file format, then the fit): one section."""
    text = "[MODEL]\nPROPERTY_FILE_FORMAT = 'MF_61'\n[UNITS]\nLENGTH = 'meter'\n[MODEL]\nFITTYP = 61\n"
    t = parse_tir(text)
    assert t.sections["MODEL"] == {"PROPERTY_FILE_FORMAT": "MF_61", "FITTYP": 61.0}
    assert t.fittyp == 61


def test_tables_and_fortran_exponents():
    text = "[SHAPE]\n{radial width}\n 1.0 0.0\n 1.0 0.4\n[DATA]\nPCX1 = 1.5D+00\n"
    assert parse_tir(text).value("PCX1") == 1.5


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("PCX1 = 1.0\n", "before the first \\[SECTION\\]"),
        ("[DATA\nPCX1 = 1\n", "malformed section header"),
        ("[A]\nPCX1 1.0\n", "line 2: expected NAME = value"),
        ("[A]\nPCX1 =\n", "line 2: a value is missing"),
        ("[A]\nPCX1 = abc\n", "neither a number nor a quoted string"),
        ("[A]\nTYRESIDE = 'LEFT\n", "unterminated string"),
        ("[A]\nPCX1 = 1\nPCX1 = 2\n", "line 3: PCX1 appears twice"),
        ("[A]\nPCX1 = 1\n[B]\n[A]\nPCX1 = 1\n", "line 5: PCX1 appears twice in \\[A\\]"),
        ("[UNITS]\nLENGTH = 'furlong'\n", "not a known unit"),
        ("[UNITS]\nANGLE = 'degree'\n", "only radians"),
        ("$ nothing but a comment\n", "no \\[SECTION\\]"),
        ("[A]\nPCX1 = 1e999\n", "not finite"),
    ],
)
def test_malformed_files_name_the_problem(text, message):
    with pytest.raises(TirError, match=message):
        parse_tir(text, source="bad.tir")


@settings(max_examples=80, deadline=None)
@given(junk=st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=40))
def test_any_line_parses_or_fails_clearly(junk):
    text = f"[A]\nPCX1 = 1.0\n{junk}\n"
    try:
        t = parse_tir(text)
    except TirError as exc:
        assert "line" in str(exc) or "SECTION" in str(exc) or "unit" in str(exc)
    else:
        assert t.value("PCX1") == 1.0 or "PCX1" in junk.upper()


def test_missing_coefficient_and_bad_fittyp():
    base = SAMPLE.read_text()
    with pytest.raises(TirError, match="missing coefficient PKY1"):
        tir.check_magic_formula(parse_tir(base.replace("PKY1 ", "XKY1 ")))
    with pytest.raises(TirError, match="FITTYP 7"):
        tir.check_magic_formula(parse_tir(base.replace("FITTYP                   = 61", "FITTYP = 7")))


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(TirError, match="not found"):
        tir.read_tir(tmp_path / "none.tir")


def test_vehicle_toml_resolves_the_tire_file_next_to_it(tmp_path):
    (tmp_path / "front.tir").write_text(SAMPLE.read_text())
    text = (
        load_vehicle("tall_suv").to_toml().replace("[tire]\n", '[tire]\nmodel = "mf61"\nfile = "front.tir"\n')
    )
    car = tmp_path / "car.toml"
    car.write_text(text)
    v = load_vehicle(car)
    assert v.tire.model == "mf61"
    assert Path(v.tire.file) == (tmp_path / "front.tir").resolve()
    assert v.tire_files() == (v.tire.file, v.tire.file)
    # round trip through the TOML writer
    again = tmp_path / "again.toml"
    v.save(again)
    assert load_vehicle(again) == v


@pytest.mark.parametrize(
    ("insert", "message"),
    [
        ('model = "mf61"\n', "needs tire.file"),
        ('model = "mf52"\n', r"\[tire\] model must be one of 'thesis', 'mf61', got 'mf52'"),
        ('model = "mf61"\nfile = "missing.tir"\n', "not found"),
        ('file = "front.tir"\n', "tire.model is not 'mf61'"),
    ],
)
def test_vehicle_tire_model_errors(tmp_path, insert, message):
    text = load_vehicle("tall_suv").to_toml().replace("[tire]\n", "[tire]\n" + insert)
    car = tmp_path / "car.toml"
    car.write_text(text)
    with pytest.raises(VehicleError, match=message):
        load_vehicle(car)
