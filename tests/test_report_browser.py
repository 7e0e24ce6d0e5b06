"""The vehicle report renders in a headless browser: not blank, with the figures' numbers."""

from __future__ import annotations

import hashlib
import html
import re
import shutil
import subprocess

import numpy as np
import pytest

from rollover.plotting.report import write_report
from rollover.standards.report import run_all
from rollover.vehicle.record import load_vehicle

BROWSERS = ("chromium", "chromium-browser", "google-chrome")


def _browser() -> str | None:
    return next((b for b in map(shutil.which, BROWSERS) if b), None)


def screenshot(page, png, profile, width: int = 1200, height: int = 1600) -> None:
    """Render ``page`` with headless Chromium into ``png`` (a fresh profile, no network)."""
    subprocess.run(
        [
            _browser(),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            f"--user-data-dir={profile}",
            f"--window-size={width},{height}",
            f"--screenshot={png}",
            page.as_uri(),
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    # a vehicle file of the user's own (named suv.toml, called my_suv inside)
    source = out / "suv.toml"
    source.write_text(
        load_vehicle("thesis").to_toml().replace('name = "thesis"', 'name = "my_suv"'), encoding="utf-8"
    )
    vehicle = load_vehicle(source)
    results = run_all(vehicle, quick=True)
    page = write_report(vehicle, results, out, tilt_angle=43.1, source=str(source), quick=True)
    return page, results, vehicle


def test_the_page_says_what_made_it(report):
    page, results, vehicle = report
    text = html.unescape(page.read_text())
    source = page.parent / "suv.toml"
    # the file given, its path and hash, not the name inside it
    assert f"rollover report --vehicle {source} --quick" in text
    assert "--vehicle my_suv" not in text
    assert str(source.resolve()) in text
    assert hashlib.sha256(source.read_bytes()).hexdigest() in text
    assert (
        "rollover version" in text and "commit" in text and re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", text)
    )
    # --quick is marked on the page
    assert "(quick run)" in text and "Quick run (--quick)" in text


def test_parameters_carry_their_units(report):
    page, results, vehicle = report
    text = html.unescape(page.read_text())
    for row in (
        "<td>mass</td><td>1740</td><td>kg</td>",
        "<td>spring_front C_1</td><td>34000</td><td>N/m</td>",
    ):
        assert row in text
    assert "<td>spring_rear C_3</td><td>0.21</td><td>m</td>" in text  # the springs
    assert "<td>lateral_d c1</td><td>1.2</td><td>-</td>" in text  # and the tire's set
    assert "<td>roll_inertia</td><td>420</td><td>kg m^2</td>" in text


def test_verdicts_are_plain_language(report):
    page, results, vehicle = report
    text = html.unescape(page.read_text())
    assert "nan %" not in text and "none (the run" not in text
    assert "not applicable: no ESC fitted" in text  # FMVSS 126 without an ESC
    assert "fmvss126</td><td>fail" not in text


def test_the_page_is_self_contained_and_holds_the_numbers(report):
    page, results, vehicle = report
    text = page.read_text()
    assert "http://" not in text and "https://" not in text  # nothing fetched
    assert text.count("data:image/png;base64,") == 4
    assert f"{vehicle.static_stability_factor:.3f}" in text and "43.1 deg" in text
    for result in results.values():
        assert result.verdict() in html.unescape(text)


def test_the_page_renders_in_headless_chromium(report, tmp_path):
    if _browser() is None:
        pytest.skip("no Chromium installed (apt-get install chromium); the page was not rendered")
    import matplotlib.image as mpimg

    page, results, vehicle = report
    png = tmp_path / "shot.png"
    screenshot(page, png, tmp_path / "profile")
    image = mpimg.imread(png)
    assert image.shape[0] >= 1000 and image.shape[1] >= 1000
    gray = image[..., :3].mean(axis=2)
    assert gray.std() > 0.05  # not a blank page
    assert (gray < 0.5).mean() > 0.005  # text and curves drawn
    # the figures' numbers are on the page the browser drew
    text = page.read_text()
    iso4138 = results["iso4138"]
    assert re.search(rf"roll gradient {iso4138.roll_gradient:.2f} deg/g", text)
    assert np.isfinite(iso4138.roll_gradient)


def test_every_procedures_json_keys_follow_the_cli_rule(report):
    from rollover.io.tables import plain
    from test_cli_conventions import key_problems

    _, results, _ = report
    for name, result in results.items():
        assert key_problems(plain(result.as_dict())) == [], name


def test_the_browser_shows_the_new_content(report, tmp_path):
    """What Chromium built from the page (its DOM) holds the provenance, units and verdicts."""
    if _browser() is None:
        pytest.skip("no Chromium installed (apt-get install chromium); the page was not rendered")
    page, results, vehicle = report
    done = subprocess.run(
        [
            _browser(),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            f"--user-data-dir={tmp_path / 'profile'}",
            "--dump-dom",
            page.as_uri(),
        ],
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    dom = html.unescape(done.stdout)
    assert 'id="provenance"' in dom and "vehicle file SHA-256" in dom
    assert 'id="quick"' in dom and "Quick run (--quick)" in dom
    assert "not applicable: no ESC fitted" in dom
    assert "<td>kg</td>" in dom and "<td>N/m</td>" in dom
