"""The loop-stability arithmetic the profile check runs without numpy, against numpy."""

from __future__ import annotations

import numpy as np
import pytest

from missionkit.mission import stability as st


@pytest.mark.parametrize("seed", range(40))
def test_the_schur_cohn_test_agrees_with_the_roots(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    # roots near the unit circle, real and in conjugate pairs, half of the cases inside
    radius = rng.uniform(0.3, 1.0 if seed % 2 else 1.2, n)
    pairs = radius[: n // 2] * np.exp(1j * rng.uniform(0, np.pi, n // 2))
    real = radius[2 * (n // 2) :] * rng.choice([-1.0, 1.0])
    roots = [*pairs, *np.conj(pairs), *real]
    coeffs = np.real(np.poly(roots)) * rng.uniform(0.5, 2.0)
    inside = bool(np.max(np.abs(np.roots(coeffs))) < 1.0)
    assert st.schur_stable(coeffs.tolist()) == inside


@pytest.mark.parametrize("seed", range(20))
def test_the_characteristic_polynomial_is_numpys(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(5, 5))
    assert np.allclose(st.characteristic(a.tolist()), np.poly(a), atol=1e-9)
    assert st.stable((a / (1.01 * np.max(np.abs(np.linalg.eigvals(a))))).tolist())
    assert not st.stable((a / (0.99 * np.max(np.abs(np.linalg.eigvals(a))))).tolist())


def test_a_state_nothing_reads_is_not_a_mode_of_the_loop() -> None:
    """A proportional controller's integral (ki 0) integrates the error for ever: a pole at
    1 that the loop never feeds back, so it does not make the loop unstable."""
    plant = st.Plant(mass=30.0, damping=4.0, period=0.1, dt=0.01)
    loop = st.velocity_loop(plant, st.Gains(kp=100.0))
    assert np.max(np.abs(np.linalg.eigvals(np.array(loop)))) == pytest.approx(1.0)
    assert st.stable(loop)
    assert not st.stable(st.velocity_loop(plant, st.Gains(kp=1e4)))


def test_the_largest_stable_scale_is_the_boundary() -> None:
    plant = st.Plant(mass=30.0, damping=4.0, period=0.1, dt=0.01)
    s = st.largest_stable_scale(lambda s: st.velocity_loop(plant, st.Gains(kp=s * 1e4)))
    assert st.stable(st.velocity_loop(plant, st.Gains(kp=s * 1e4)))
    assert not st.stable(st.velocity_loop(plant, st.Gains(kp=s * 1e4 * (1 + 1e-5))))
    a = plant.decay  # proportional control alone: kp = d (1 + a) / (1 - a)
    assert s * 1e4 == pytest.approx(4.0 * (1 + a) / (1 - a), rel=1e-5)
    assert st.largest_stable_scale(lambda s: st.velocity_loop(plant, st.Gains(kp=1.0))) == 1.0
