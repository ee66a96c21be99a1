"""The fit of Fast Lerp to a measured BRDF (fastlerp_kernel.fit): a MERL file tabulated from a
lerp lobe of known colour and s fits back to them in BRDF space (x = -log10(1 - s) within
0.02, colour within 1%); the image refinement, started away from the truth, finds
s and the colour again from renders of the true lobe (x within 0.15, colour within 3%)
and reports a residual within its noise floor; bad BRDFs, and an image stage without
a kernel material for the BRDF, are ValueErrors that say so."""

from __future__ import annotations

import numpy as np
import pytest
from fastlerp_kernel import fit, merl

COLOR = (0.8, 0.5, 0.3)


def lerp_table(s: float) -> np.ndarray:
    """The MERL table of the lerp lobe (COLOR, s). The lobe's density is singular (integrable)
    at the mirror direction, which is exactly theta_half = 0, row 0 of the table: row 1 stands
    in for it, as a measurement averages over its cell."""
    table = merl.tabulate(fit.lerp_brdf(COLOR, s))
    table[:, 0] = table[:, 1]
    return table


@pytest.mark.parametrize("s", [0.3, 0.9])
def test_brdf_fit_recovers_a_tabulated_lerp_lobe(s, tmp_path):
    path = tmp_path / f"lerp_{s:g}.binary"
    merl.write(path, lerp_table(s))
    result = fit.fit_brdf(merl.read(path))
    assert abs(fit.x_of(result.smoothness) - fit.x_of(s)) <= 0.02, result
    np.testing.assert_allclose(result.color, COLOR, rtol=0.01)
    assert result.stage == "brdf" and result.residual == result.brdf_residual


def test_image_refinement_recovers_s_and_colour_from_a_start_away():
    s_true = 0.8
    truth = {"type": "lerp", "color": list(COLOR), "smoothness": s_true}
    start = fit.Fit((0.6, 0.6, 0.6), fit.smoothness_of(fit.x_of(s_true) + 0.35), 0.2, "brdf", 0.2)
    result = fit.refine_on_images(truth, start, size=32, samples=64, reference_samples=256,
                                  span=0.5)  # fmt: skip
    assert abs(fit.x_of(result.smoothness) - fit.x_of(s_true)) <= 0.15, result
    np.testing.assert_allclose(result.color, COLOR, rtol=0.03)
    assert result.stage == "images"
    assert 0.0 < result.residual <= result.noise_floor, result


def test_fit_measured_unpacks_as_colour_s_residual():
    brdf = merl.make(merl.lambert((0.5, 0.4, 0.3)))
    color, s, residual = fit.fit_measured(brdf, images=False)
    assert s <= 0.01  # a Lambertian BRDF is the lerp lobe at s = 0
    np.testing.assert_allclose(color, (0.5, 0.4, 0.3), rtol=0.01)
    assert residual < 0.01


class Broken:
    def __init__(self, value):
        self.value = value

    def eval(self, wo, wi):
        return np.full((len(wi), 3), self.value)


@pytest.mark.parametrize(
    "brdf, message",
    [(Broken(np.nan), "finite"), (Broken(0.0), "reflects nothing")],
)
def test_bad_brdfs_are_named(brdf, message):
    with pytest.raises(ValueError, match=message):
        fit.fit_brdf(brdf)


def test_the_image_stage_renders_a_merl_brdf_and_refuses_anything_else():
    """The default reference is the kernel's measured material, which takes a MerlBRDF (or a
    MERL file's path): anything else is refused before any fitting."""
    with pytest.raises(ValueError, match="must be a fastlerp_kernel.merl.MerlBRDF"):
        fit.fit_measured(Broken(1.0))
