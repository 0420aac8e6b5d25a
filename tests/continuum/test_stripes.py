"""No grid-scale (odd-even) stripes in nu(z, t) on a vibrated run (SPEC §5)."""
import numpy as np
import pytest


def stripe_measure(nu: np.ndarray) -> float:
    """Largest odd-even amplitude: where three consecutive second differences alternate in
    sign, the smallest of them / 4 (a pure (-1)^k A pattern gives A; a smooth front gives 0)."""
    c = nu[:, 2:] - 2 * nu[:, 1:-1] + nu[:, :-2]
    a, b, d = c[:, :-2], c[:, 1:-1], c[:, 2:]
    alt = (a * b < 0) & (b * d < 0)
    amp = np.minimum(np.minimum(np.abs(a), np.abs(b)), np.abs(d)) / 4
    return float(np.where(alt, amp, 0.0).max())


def test_measure_detects_stripes():
    z = np.linspace(0, 1, 161)
    smooth = np.exp(-((z - 0.3) / 0.1) ** 2)[None, :]
    striped = smooth + 0.01 * (-1) ** np.arange(161)[None, :]
    assert stripe_measure(smooth) < 1e-4
    assert stripe_measure(striped) == pytest.approx(0.01, rel=0.2)


@pytest.mark.parametrize("bc", ["new", "old"])
def test_vibrated_run_has_no_stripes(bc):
    from granflow.config import load_config
    from granflow.scenarios.runner import run

    ds, _ = run(load_config("vibrated", [f"bc={bc}", "vibration.cycles=4", "vibration.periodic_tolerance=1"]))
    nu = ds.nu.values
    assert stripe_measure(nu) < 0.01 * (nu.max() - nu.min())
