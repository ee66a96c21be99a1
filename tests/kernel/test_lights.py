"""Each light type on its own (pbrt-style light tests): a direction sampled toward the
light has the pdf that MIS computes when a BSDF ray reaches the light the same way, the
mean of L cos / pdf is the irradiance in closed form (tests/light_cases.py), and a
render of the lit plane shows irradiance / pi. Then the light pick: the light tree's
pmf of a pick is the pmf MIS computes, it sums to at most one over the lights (one with
the power CDF), a sun takes its share, lights below the horizon get none, and picks
follow it; the tree and the power CDF render the same image."""

from __future__ import annotations

import math

import fastlerp_kernel as fk
import light_cases as lc
import numpy as np
import pytest
from fastlerp_kernel import _core
from fastlerp_kernel.packing import LIGHT_DTYPE, LIGHT_TRIANGLE, frame_params
from scipy import special
from stats import ALPHA, chi2_test, sidak_alpha, z_test_images

CASE_IDS = [c.name for c in lc.CASES]
POINTS = np.array([[0.0, 0.0, 0.0], [0.7, -0.6, 0.0], [-0.8, 0.5, 0.0], [0.4, 0.9, 0.0]])


def _packed(case):
    """The case's light as the kernel sees it (one Light row) and its triangle."""
    if case.light is None:
        row = np.zeros((), LIGHT_DTYPE)
        row["type"] = LIGHT_TRIANGLE
        row["radiance"] = case.strength
        row["cos_half_spot"] = -1.0
        return row, case.triangle.astype(np.float32).ravel()
    prepared = fk.prepare(lc.scene(case))
    return prepared.lights[0], np.zeros(9, np.float32)


def _sample(case, x, u):
    row, tri = _packed(case)
    x = np.ascontiguousarray(x, np.float32)
    return _core.light_sample_records(
        np.frombuffer(row.tobytes(), np.uint8), tri, x, np.ascontiguousarray(u, np.float32)
    )


def _hits(case, org, dirs):
    row, tri = _packed(case)
    return _core.light_hit_records(
        np.frombuffer(row.tobytes(), np.uint8), tri,
        np.ascontiguousarray(org, np.float32), np.ascontiguousarray(dirs, np.float32),
    )  # fmt: skip


@pytest.mark.parametrize("case", lc.CASES, ids=CASE_IDS)
def test_sampled_pdf_equals_the_pdf_of_a_hit_on_the_light(case):
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-1, 1, (512, 2)), np.zeros((512, 1))], axis=1)
    s = _sample(case, x, rng.random((512, 2)))
    valid = s["valid"].astype(bool)
    assert valid.mean() > 0.9, f"only {valid.mean():.2f} of the samples are valid"
    if s["delta"][valid].all():
        assert case.name in ("point", "spot", "sun_delta")
        return
    assert not s["delta"][valid].any()
    h = _hits(case, x[valid], s["wi"][valid])
    assert (h["t"] > 0).all(), "every sampled direction reaches the light"
    np.testing.assert_allclose(h["t"], s["dist"][valid], rtol=2e-3)
    np.testing.assert_allclose(h["pdf"], s["pdf"][valid], rtol=2e-3)
    np.testing.assert_allclose(h["radiance"], s["radiance"][valid], rtol=1e-5)


def test_solid_angle_sampling_is_used_for_near_lights_and_area_sampling_for_far_ones():
    # uniform in solid angle: every sample of a near light has the same pdf
    x = np.zeros((64, 3))
    u = np.random.default_rng(2).random((64, 2))
    for name, uniform in [("rectangle_near", True), ("triangle_near", True),
                          ("rectangle_far", False), ("triangle_far", False)]:  # fmt: skip
        case = next(c for c in lc.CASES if c.name == name)
        pdf = _sample(case, x, u)["pdf"]
        spread = pdf.max() / pdf.min() - 1
        assert (spread < 1e-5) == uniform, f"{name}: pdf spread {spread:.2e}"


N_IRRADIANCE = 8192
N_Z_TESTS = len(lc.CASES) * len(POINTS)


@pytest.mark.parametrize("case", lc.CASES, ids=CASE_IDS)
def test_mean_of_radiance_cos_over_pdf_is_the_irradiance(case):
    rng = np.random.default_rng(3)
    expected = lc.irradiance(case, POINTS)
    for p, e in zip(POINTS, expected, strict=True):
        s = _sample(case, np.tile(p, (N_IRRADIANCE, 1)), rng.random((N_IRRADIANCE, 2)))
        valid = s["valid"].astype(bool)
        cos = np.maximum(s["wi"][:, 2], 0.0)
        f = np.where(valid, s["radiance"][:, 0] * cos / np.where(valid, s["pdf"], 1.0), 0.0)
        if s["delta"][valid].any():  # no noise: exact
            assert f.std() <= 1e-6 * max(e, 1e-12)
            assert math.isclose(f.mean(), e, rel_tol=1e-4), (p, f.mean(), e)
            continue
        se = f.std(ddof=1) / math.sqrt(N_IRRADIANCE)
        z = abs(f.mean() - e) / max(se, 1e-12 * e)
        pval = special.erfc(z / math.sqrt(2))
        assert pval > sidak_alpha(
            ALPHA, N_Z_TESTS
        ), f"at {p}: mean {f.mean():.6g} vs irradiance {e:.6g} (z = {z:.2f})"


@pytest.mark.parametrize("case", lc.CASES, ids=CASE_IDS)
def test_render_of_the_lit_plane_is_irradiance_over_pi(case):
    lc.assert_renders_irradiance_over_pi(case)


# ---- the pick ---------------------------------------------------------------


def _frame_bytes(prepared, sampler):
    f = frame_params(prepared.scene, {"max_bounces": 0}, "nee", 0, sampler, total_samples=1)
    return np.frombuffer(f.tobytes(), np.uint8)


def _shading_points(n, seed):
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(-3, 3, (n, 2)), rng.uniform(0, 1, (n, 1))], axis=1)
    normal = rng.normal(size=(n, 3))
    normal[:, 2] = np.abs(normal[:, 2]) + 0.5  # mostly up: the lights are above
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return x.astype(np.float32), normal.astype(np.float32)


@pytest.mark.parametrize("sampler", ["tree", "power"])
def test_pmf_of_a_pick_is_the_pmf_mis_computes_and_sums_to_one(sampler):
    prepared = fk.prepare(lc.many_lights_scene())
    bounded = prepared.core.light_count - 1  # all but the sun
    assert prepared.core.light_tree_nodes == 2 * bounded - 1
    x, normal = _shading_points(200, 6)
    u = np.random.default_rng(7).random(200).astype(np.float32)
    frame = _frame_bytes(prepared, sampler)
    picks = prepared.core.light_picks(frame, x, normal, u)
    ok = picks["index"] != 0xFFFFFFFF
    assert ok.mean() > 0.8
    np.testing.assert_allclose(picks["pmf_of_index"][ok], picks["pmf"][ok], rtol=1e-5)
    # A pick fails where the tree finds no light that can reach (x, n) below a
    # node (pbrt-v4's too): the pmfs sum to at most one, to one with the CDF.
    pmfs = prepared.core.light_pmfs(frame, x, normal)
    np.testing.assert_allclose(pmfs[:, 0], 0.5, rtol=1e-5, err_msg="the sun: half the picks")
    total = pmfs.sum(axis=1)
    assert (total <= 1 + 1e-5).all() and total.mean() > 0.8
    if sampler == "power":
        np.testing.assert_allclose(total, 1.0, rtol=1e-5)


def test_tree_gives_no_pick_to_lights_below_the_horizon():
    prepared = fk.prepare(lc.many_lights_scene())
    x = np.array([[0.0, 0.0, 1.0]], np.float32)
    down = np.array([[0.0, 0.0, -1.0]], np.float32)
    pmfs = prepared.core.light_pmfs(_frame_bytes(prepared, "tree"), x, down)[0]
    # the kernel's order: the sun (infinite) first, then the other analytic lights as given
    bounded = prepared.lights[:-1]
    below = [1 + i for i, li in enumerate(bounded) if li["p"][2] + 0.4 < 1.0]
    above = [1 + i for i, li in enumerate(bounded) if li["p"][2] - 0.4 > 1.0]
    assert below and above
    assert pmfs[below].sum() > 0 and pmfs.sum() > 0.5 and (pmfs[above] == 0).all()


def test_tree_picks_follow_its_pmf():
    prepared = fk.prepare(lc.many_lights_scene())
    frame = _frame_bytes(prepared, "tree")
    x, normal = _shading_points(1, 8)
    n = 200_000
    u = np.random.default_rng(9).random(n).astype(np.float32)
    picks = prepared.core.light_picks(frame, np.repeat(x, n, 0), np.repeat(normal, n, 0), u)
    pmf = prepared.core.light_pmfs(frame, x, normal)[0]
    index = np.where(picks["index"] == 0xFFFFFFFF, len(pmf), picks["index"])
    observed = np.bincount(index, minlength=len(pmf) + 1)
    expected = np.append(pmf, max(0.0, 1.0 - pmf.sum())) * n  # the last: no light
    res = chi2_test(observed, expected)
    assert res.passed(ALPHA), res.summary()


def test_tree_and_power_cdf_render_the_same_image_and_the_tree_has_less_noise():
    prepared = fk.prepare(lc.many_lights_scene())
    a = fk.render(prepared, samples=256, max_bounces=1, seed=10, light_sampler="tree")
    b = fk.render(prepared, samples=256, max_bounces=1, seed=11, light_sampler="power")
    res = z_test_images(
        a.combined[..., :3], a.variance, a.count[..., None],
        b.combined[..., :3], b.variance, b.count[..., None], alpha=ALPHA,
    )  # fmt: skip
    assert res.passed, res.summary()
    assert a.variance.mean() < b.variance.mean()


def test_a_constant_world_is_not_light_sampled():
    s = lc.scene(lc.CASES[0])
    s.set_world([0.3, 0.3, 0.3], 1.0)
    prepared = fk.prepare(s)
    x, normal = _shading_points(8, 12)
    normal[:] = [0.0, 0.0, 1.0]
    pmfs = prepared.core.light_pmfs(_frame_bytes(prepared, "tree"), x, normal)
    world = [i for i, li in enumerate(prepared.lights) if li["type"] == 4]
    assert world, "the world is in the lights buffer (escaped rays read it)"
    # the kernel orders infinite lights first: the world is light 0, the point light 1
    np.testing.assert_array_equal(pmfs[:, 0], 0.0)
    np.testing.assert_allclose(pmfs[:, 1], 1.0)


# ---- the light API over a prepared scene (fastlerp_kernel.light_records) --------------


def test_light_records_of_one_light_are_the_per_light_records():
    case = next(c for c in lc.CASES if c.name == "rectangle_near")
    prepared = fk.prepare(lc.scene(case))
    rng = np.random.default_rng(13)
    x = np.concatenate([rng.uniform(-1, 1, (64, 2)), np.zeros((64, 1))], axis=1)
    u = rng.random((64, 3))
    mine = fk.light_records(prepared, "sample_one", x, None, u, light=0)
    theirs = _sample(case, x, u[:, :2])
    assert mine.keys() == theirs.keys()
    for key in mine:
        np.testing.assert_array_equal(mine[key], theirs[key], err_msg=key)
    hits = fk.light_records(prepared, "hit_one", x, None, mine["wi"], light=0)
    np.testing.assert_array_equal(hits["pdf"], _hits(case, x, mine["wi"])["pdf"])


def test_light_records_bad_input_raises_value_error():
    prepared = fk.prepare(lc.scene(lc.CASES[0]))
    x, u = np.zeros((4, 3)), np.full((4, 3), 0.5)
    with pytest.raises(ValueError, match="op must be one of"):
        fk.light_records(prepared, "shine", x, None, u)
    with pytest.raises(ValueError, match="light must index the scene's 1 lights"):
        fk.light_records(prepared, "sample_one", x, None, u, light=1)
    with pytest.raises(ValueError, match=r"v: uniforms must lie in \[0, 1\)"):
        fk.light_records(prepared, "sample", x, None, u + 1)
    with pytest.raises(ValueError, match="v must have 4 rows like x"):
        fk.light_records(prepared, "hit_one", x, None, u[:3])
    with pytest.raises(ValueError, match="must have non-zero length"):
        fk.light_records(prepared, "intersect", x, None, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="prepared must be a fastlerp_kernel.Prepared"):
        fk.light_records(lc.scene(lc.CASES[0]), "sample", x, None, u)
    with pytest.raises(ValueError, match="light_sampler must be one of"):
        fk.light_records(prepared, "pick", x, None, u, light_sampler="bvh")
