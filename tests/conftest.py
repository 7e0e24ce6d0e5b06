"""Shared fixtures: vehicles and a few runs reused across tests (session scope)."""

from __future__ import annotations

import os

import pytest

from rollover import load_vehicle, reference_steer_angle, simulate
from rollover.maneuvers import standard as M
from rollover.units import KMH


def pytest_configure(config):
    """Figures draw off screen, whatever the machine's display: the library picks no backend.

    Set before any test module loads matplotlib, and inherited by the commands the tests start.
    """
    os.environ["MPLBACKEND"] = "Agg"


@pytest.fixture(scope="session")
def sedan():
    return load_vehicle("thesis")


@pytest.fixture(scope="session")
def suv():
    return load_vehicle("tall_suv")


@pytest.fixture(scope="session")
def sedan_reference(sedan):
    return reference_steer_angle(sedan)


@pytest.fixture(scope="session")
def sedan_fishhook(sedan, sedan_reference):
    """Fishhook at 80 km/h: the default sedan lifts two wheels."""
    return simulate(sedan, M.fishhook(6.5 * sedan_reference), speed=80 * KMH)
