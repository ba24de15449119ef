"""Plate materials and the moving-plate reflection coefficient."""

from __future__ import annotations

import numpy as np
import pytest

from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import (
    ALUMINIUM,
    COPPER,
    Plate,
    reflection_coefficient,
    reflection_coefficient_slope,
    seed_skin_depth,
    skin_depth,
)


def transfer_solution(s: float, kv: float, plate: Plate) -> complex:
    """R from the four interface conditions solved as a linear system (independent of the
    closed form): Bz'' = (s^2 + j mu0 sigma k.V) Bz in the plate, Laplace outside, Bz and
    dBz/dz continuous at z = 0 and z = -b; incident exp(s z) from above."""
    g = np.sqrt(s * s + 1j * MU0 * plate.conductivity * kv)
    b = plate.thickness
    # unknowns: R, C, D, T with Bz = exp(sz) + R exp(-sz) above, C e^{gz} + D e^{-gz} inside, T e^{sz} below
    a = np.array(
        [
            [1, -1, -1, 0],
            [-s, -g, g, 0],
            [0, np.exp(-g * b), np.exp(g * b), -np.exp(-s * b)],
            [0, g * np.exp(-g * b), -g * np.exp(g * b), -s * np.exp(-s * b)],
        ],
        dtype=complex,
    )
    rhs = np.array([-1, -s, 0, 0], dtype=complex)
    return complex(np.linalg.solve(a, rhs)[0])


@pytest.mark.parametrize("s,kv", [(20.0, -400.0), (20.0, 400.0), (150.0, -3000.0), (5.0, -2.0), (600.0, -1e5)])
def test_reflection_matches_interface_solution(s: float, kv: float) -> None:
    plate = Plate(thickness=0.01, conductivity=3.8e7)
    r = complex(reflection_coefficient(np.array(s), np.array(kv), plate))
    assert r == pytest.approx(transfer_solution(s, kv, plate), rel=1e-9, abs=1e-12)


def test_reflection_limits() -> None:
    plate = Plate(thickness=0.01, conductivity=3.8e7)
    assert reflection_coefficient(np.array(20.0), np.array(0.0), plate) == 0.0
    # a fast, thick plate reflects like a perfect conductor: R -> -1
    r = complex(reflection_coefficient(np.array(20.0), np.array(-1e9), plate))
    assert abs(r + 1.0) < 2e-3
    # |R| <= 1: a passive plate never amplifies
    s = np.linspace(1.0, 2000.0, 400)
    r_all = reflection_coefficient(s, -s * 50.0, plate)
    assert np.all(np.abs(r_all) <= 1.0 + 1e-12)
    assert np.all(r_all.real <= 0.0)  # repulsion for every component


def test_slope_matches_finite_difference() -> None:
    plate = Plate(thickness=0.006, conductivity=3.8e7)
    s = np.array([10.0, 80.0, 500.0])
    kv = np.array([-300.0, 2000.0, -1e4])
    c = MU0 * plate.conductivity
    h = 1e-4 * np.abs(kv)
    # d = -j c kv, so dR/dd = dR/dkv / (-j c)
    numeric = (
        (reflection_coefficient(s, kv + h, plate) - reflection_coefficient(s, kv - h, plate)) / (2 * h) / (-1j * c)
    )
    np.testing.assert_allclose(reflection_coefficient_slope(s, kv, plate), numeric, rtol=1e-6)


def test_conductivity_temperature_seed_eq6() -> None:
    assert ALUMINIUM.conductivity(22.0) == 3.8e7
    assert ALUMINIUM.conductivity(122.0) == pytest.approx(3.8e7 / (1 + 0.0043 * 100))
    assert COPPER.conductivity(72.0) == pytest.approx(5.8e7 / (1 + 0.0039 * 50))
    # aluminium loses conductivity faster than copper
    assert ALUMINIUM.conductivity(100.0) / ALUMINIUM.conductivity(22.0) < COPPER.conductivity(
        100.0
    ) / COPPER.conductivity(22.0)
    with pytest.raises(ValueError, match="outside the range"):
        ALUMINIUM.conductivity(-300.0)


def test_skin_depths() -> None:
    sigma, tau, v = 3.8e7, 0.16, 19.44
    f = v / (2 * tau)
    assert skin_depth(f, sigma) == pytest.approx(1.0 / np.sqrt(np.pi * f * MU0 * sigma))
    assert float(skin_depth(f, sigma)) / float(seed_skin_depth(tau, sigma, v)) == pytest.approx(np.sqrt(2.0))
    assert 0.009 < float(skin_depth(f, sigma)) < 0.012  # about one plate thickness at 70 km/h
