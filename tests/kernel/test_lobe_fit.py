"""The lobe-space fit of the Cycles proxy (bench/lobe_fit.py): every binned lobe carries unit
mass at every scale, the proxy's masses follow the node's clamped incidence lines, and the fit
lands nearer the lerp lobe than the single-lobe proxy it starts from."""

import numpy as np
import pytest

from bench import lobe_fit, single_lobe

INCIDENCES = (0.0, 60.0)


@pytest.fixture(scope="module")
def lobes():
    return lobe_fit.Lobes(count=20_000, lerp_count=100_000, incidences=INCIDENCES)


def test_every_lobe_has_unit_mass_at_every_scale(lobes):
    for m in (lobes.diffuse, lobes.ggx[:, 0], lobes.ggx[:, -1], lobes.lerp(0.5)):
        for k in (1, *lobe_fit.SCALES):
            np.testing.assert_allclose(lobe_fit.coarse(m, k).sum(axis=(-2, -1)), 1.0, atol=1e-9)
    assert lobe_fit.incidence_weights().sum() == pytest.approx(1.0)


def test_proxy_weights_follow_the_incidence_as_the_node_clamps_them(lobes):
    r = lobes.grid[10]
    p = {"ROUGHNESS": r, "DIFFUSE_MIX": 0.2, "DIFFUSE_SLOPE": 1.0, "ROUGHNESS_2": r,
         "GLOSSY_2": 0.0, "GLOSSY_2_SLOPE": 0.0}  # fmt: skip
    m = np.clip(0.2 + 1.0 * (1.0 - np.cos(np.radians(INCIDENCES))), 0.0, 1.0)  # 0.2, 0.7
    expected = m[:, None, None] * lobes.diffuse + (1.0 - m)[:, None, None] * lobes.ggx[:, 10]
    np.testing.assert_allclose(lobes.proxy(p), expected, atol=1e-12)


def test_fit_is_nearer_the_lerp_lobe_than_the_single_lobe(lobes):
    s = 0.5
    r = single_lobe.roughness(s)
    single = {"ROUGHNESS": r, "DIFFUSE_MIX": single_lobe.diffuse_mix(s), "ROUGHNESS_2": r,
              **lobe_fit.UNUSED}  # fmt: skip
    entry = lobe_fit.fit_knot(lobes, s)
    # Full counts, ten incidences: 0.578 -> 0.405 (README, Calibration).
    assert entry["lobe_distance_fit"] < lobes.distance(s, single) - 0.05
    assert "second lobe" in entry["terms"]
