"""The vehicle report renders in a headless browser: not blank, with the figures' numbers."""

from __future__ import annotations

import html
import re
import shutil
import subprocess

import numpy as np
import pytest

from rollover.standards.report import run_all, write_report
from rollover.vehicle import load_vehicle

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
    vehicle = load_vehicle("thesis")
    results = run_all(vehicle, quick=True)
    return write_report(vehicle, results, out, tilt_angle=43.1), results, vehicle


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
    from rollover.cli._common import plain
    from test_cli_conventions import key_problems

    _, results, _ = report
    for name, result in results.items():
        assert key_problems(plain(result.as_dict())) == [], name
