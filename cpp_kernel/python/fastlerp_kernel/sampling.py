"""The samplers on the CPU: Fast Lerp (Liu Chenghao 2018) and the GGX reference.

Directions are in the local shading frame (normal = +z). ``wo`` points from
the surface toward the viewer and need not be unit length; returned
directions point away from the surface on ``wo``'s side. Densities are per
steradian. See cpp_kernel/include/fastlerp/bsdf.h for the full contract.
"""

from __future__ import annotations

import numpy as np

from . import _core
from ._checks import MAX_COUNT, MAX_SEED, integer, real, unit_directions, unit_vector

LOBE_LERP = 0
LOBE_GGX = 1

# Flags of a sample (bsdf.h): a valid direction, a Dirac direction, a density
# without closed form (lerp_pdf computes it); 0 means absorbed.
SAMPLE_REFLECT = 1
SAMPLE_DELTA = 2
SAMPLE_IMPLICIT = 4


def lobe_param(lobe, param) -> tuple[int, float]:
    """(lobe, its parameter): s for LOBE_LERP, alpha for LOBE_GGX, both in [0, 1]."""
    lobe = integer("lobe", lobe, LOBE_LERP, LOBE_GGX)
    return lobe, real("s" if lobe == LOBE_LERP else "alpha", param, 0.0, 1.0)


def sample_records(lobe, wo, param, count, seed):
    """Every field of ``count`` samples: (dirs (count, 3), pdf, weight, flags).

    ``lobe`` is LOBE_LERP (``param`` = s) or LOBE_GGX (``param`` = alpha);
    sample ``i`` uses the uniforms ``uniform_hash(count, 0, seed)[i]``.
    """
    lobe, param = lobe_param(lobe, param)
    return _core.sample_records(
        lobe,
        unit_vector("wo", wo),
        param,
        integer("count", count, 1, MAX_COUNT),
        integer("seed", seed, 0, MAX_SEED),
    )


def sample_lerp(wo, s, count, seed) -> np.ndarray:
    """Draw ``count`` Fast Lerp directions, float32 (count, 3); the weight is 1."""
    return sample_records(LOBE_LERP, wo, s, count, seed)[0]


def lerp_pdf(wo, s, dirs) -> np.ndarray:
    """Implied solid-angle density of ``sample_lerp`` at ``dirs`` (count,).

    At s = 1 the sampler is a Dirac delta and this returns 0 everywhere.
    """
    return _core.lerp_pdf(
        unit_vector("wo", wo), real("s", s, 0.0, 1.0), unit_directions("dirs", dirs)
    )


def sample_ggx(wo, alpha, count, seed) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``count`` GGX visible-normal samples: (dirs (count, 3), weights (count,)).

    weights = f * cos / pdf; a reflection below the surface has weight 0.
    """
    dirs, _, weights, _ = sample_records(LOBE_GGX, wo, alpha, count, seed)
    return dirs, weights


def ggx_pdf(wo, alpha, dirs) -> np.ndarray:
    """Solid-angle density of ``sample_ggx`` at ``dirs`` (count,)."""
    return _core.ggx_pdf(
        unit_vector("wo", wo), real("alpha", alpha, 0.0, 1.0), unit_directions("dirs", dirs)
    )


def ggx_eval(wo, alpha, dirs) -> np.ndarray:
    """GGX f * cos(theta_i) at ``dirs`` (count,), achromatic (colour 1)."""
    return _core.ggx_eval(
        unit_vector("wo", wo), real("alpha", alpha, 0.0, 1.0), unit_directions("dirs", dirs)
    )


def uniform_hash(count, block, seed) -> np.ndarray:
    """The raw pcg4d words (count, 4) uint32 behind sample ``i`` of dimension ``block``."""
    return _core.hash_words(
        integer("count", count, 1, MAX_COUNT),
        integer("block", block, 0, (1 << 32) - 1),
        integer("seed", seed, 0, MAX_SEED),
    )


def sampler_args(sampler, pixel, count, group, seed, sample_total) -> tuple:
    """The checked arguments of ``sampler_uniforms``, the sampler as its FL_SAMPLER_* index."""
    samplers = tuple(_core.SAMPLERS)
    if sampler not in samplers:
        raise ValueError(f"sampler must be one of {samplers}, got {sampler!r}")
    return (
        samplers.index(sampler),
        integer("pixel", pixel, 0, (1 << 32) - 1),
        integer("count", count, 1, int(_core.MAX_SAMPLES)),
        integer("group", group, 0, (1 << 32) - 1),
        integer("seed", seed, 0, MAX_SEED),
        integer("sample_total", sample_total, 1, int(_core.MAX_SAMPLES)),
    )


def sampler_uniforms(sampler, pixel, count, group, seed, sample_total) -> np.ndarray:
    """The uniforms (count, 4) float32 of dimension group ``group`` of samples 0 <= i <
    ``count`` of pixel index ``pixel`` in a frame of ``sample_total`` samples, as the path
    tracer draws them (sampler.h; ``sampler`` is "sobol" or "random")."""
    return _core.sampler_uniforms(*sampler_args(sampler, pixel, count, group, seed, sample_total))


def _measured_block(brdf):
    from .merl import as_brdf

    return as_brdf("brdf", brdf).block()


def sample_measured(brdf, wo, count, seed):
    """``count`` samples of a measured BRDF's tables (measured.h; ``brdf`` a
    merl.MerlBRDF or a MERL file's path): (dirs (count, 3), pdf, weight, flags), the
    weight f_avg cos / pdf with f_avg the mean of the table's three channels; sample
    ``i`` uses the uniforms ``uniform_hash(count, 0, seed)[i]``."""
    return _core.measured_sample_records(
        _measured_block(brdf),
        unit_vector("wo", wo),
        integer("count", count, 1, MAX_COUNT),
        integer("seed", seed, 0, MAX_SEED),
    )


def measured_pdf(brdf, wo, dirs) -> np.ndarray:
    """Solid-angle density of ``sample_measured`` at ``dirs`` (count,)."""
    return _core.measured_pdf_f(
        _measured_block(brdf), unit_vector("wo", wo), unit_directions("dirs", dirs)
    )[0]


def measured_eval(brdf, wo, dirs) -> np.ndarray:
    """The kernel's lookup of a measured BRDF: f (count, 3) RGB at ``dirs`` (not times
    cos; merl.MerlBRDF.eval with "linear" is its float64 reference)."""
    return _core.measured_pdf_f(
        _measured_block(brdf), unit_vector("wo", wo), unit_directions("dirs", dirs)
    )[1]
