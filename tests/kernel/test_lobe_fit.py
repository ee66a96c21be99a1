"""The lobe-space fit of the Cycles proxy (bench/lobe_fit.py): every binned lobe carries unit
mass at every scale, the proxy's masses follow the node's clamped incidence lines, a bent
normal turns a lobe's mirror direction toward the normal, and the fit lands nearer the lerp
lobe than the single-lobe proxy it starts from, the bent normals nearer still."""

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
    p = {**lobe_fit.UNUSED, "ROUGHNESS": r, "DIFFUSE_MIX": 0.2, "DIFFUSE_SLOPE": 1.0,
         "ROUGHNESS_2": r}  # fmt: skip
    m = np.clip(0.2 + 1.0 * (1.0 - np.cos(np.radians(INCIDENCES))), 0.0, 1.0)  # 0.2, 0.7
    expected = m[:, None, None] * lobes.diffuse + (1.0 - m)[:, None, None] * lobes.ggx[:, 10]
    np.testing.assert_allclose(lobes.proxy(p), expected, atol=1e-12)


def test_bent_normal_turns_the_mirror_direction_toward_the_normal(lobes):
    """n' = normalize(n + k v) at 60 degrees: k = 0 leaves the lobe as it was; k = 1 puts n'
    halfway to v, so a sharp lobe's peak moves from the mirror direction (60 degrees on the
    far side) to the normal; what falls below the surface is lost, never more than 1."""
    j = 0  # the sharpest roughness of the grid
    assert lobes.grid[j] == pytest.approx(0.02)
    np.testing.assert_allclose(lobes.ggx_at(lobes.grid[j], np.zeros(2)), lobes.ggx[:, j])
    half = lobes.ggx_at(lobes.grid[j], np.ones(2))
    assert lobe_fit.bend_alpha(1.0, np.radians(60.0)) == pytest.approx(np.radians(30.0))

    def peak_cell(direction):
        return np.argmax(lobe_fit.masses(np.array([direction]), np.ones(1)))

    mirror = np.array([-np.sin(np.radians(60.0)), 0.0, np.cos(np.radians(60.0))])
    assert np.argmax(lobes.ggx[1, j]) == peak_cell(mirror)
    assert np.argmax(half[1]) == peak_cell(np.array([0.0, 0.0, 1.0]))
    bent = lobe_fit.bent_ggx_masses(60.0, 0.5, 0.5, 20_000, 3)
    assert 0.8 < bent.sum() < 1.0  # a broad lobe about n' reaches below the surface


def test_fit_is_nearer_the_lerp_lobe_than_the_single_lobe(lobes):
    s = 0.5
    r = single_lobe.roughness(s)
    single = {"ROUGHNESS": r, "DIFFUSE_MIX": single_lobe.diffuse_mix(s), "ROUGHNESS_2": r,
              **lobe_fit.UNUSED}  # fmt: skip
    entry = lobe_fit.fit_knot(lobes, s)
    # Full counts, ten incidences: 0.578 -> 0.405 (README, Calibration).
    assert entry["lobe_distance_fit"] < lobes.distance(s, single) - 0.05
    assert "second lobe" in entry["terms"]
    # Full counts: 0.405 without the bent normals (the previous table) -> 0.26 with them.
    assert "bent normals" in entry["terms"]
    assert entry["lobe_distance"]["bent normals"] < entry["lobe_distance"]["second lobe"] - 0.05
