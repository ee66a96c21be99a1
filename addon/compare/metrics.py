"""Image metrics of a comparison (numpy only): the paper's relative error, noise, trade curves.

Images are (H, W, 3) linear RGB; ``weight`` is an (H, W) coverage mask (a
material's share of each pixel) or None for the whole image.
"""

from __future__ import annotations

import math

import numpy as np

SQRT_2_OVER_PI = math.sqrt(2.0 / math.pi)


def _weights(image: np.ndarray, weight) -> np.ndarray:
    if weight is None:
        return np.ones(image.shape[:2] + (1,), np.float64)
    weight = np.asarray(weight, np.float64)
    if weight.shape != image.shape[:2]:
        raise ValueError(f"weight has shape {weight.shape}, the image {image.shape[:2]}")
    return weight[..., None]


def relative_error(a, b, weight=None) -> float:
    """The paper's relative error sum|A - B| / sum|B| (B the reference), weighted per pixel."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.shape != b.shape:
        raise ValueError(f"images differ in shape: {a.shape} and {b.shape}")
    w = _weights(b, weight)
    denominator = float(np.sum(w * np.abs(b)))
    if denominator <= 0.0:
        return math.nan
    return float(np.sum(w * np.abs(a - b))) / denominator


def noise_floor(var_a, var_b, b, weight=None) -> float:
    """The relative error two noisy renders of one image have on average, sqrt(2/pi) sum sigma /
    sum|B|, from the per-pixel variances of their means (the error's part due to noise)."""
    b = np.asarray(b, np.float64)
    sigma = np.sqrt(np.asarray(var_a, np.float64) + np.asarray(var_b, np.float64))
    w = _weights(b, weight)
    denominator = float(np.sum(w * np.abs(b)))
    if denominator <= 0.0:
        return math.nan
    return SQRT_2_OVER_PI * float(np.sum(w * sigma)) / denominator


def relative_rmse(a, reference, weight=None, reference_variance=None) -> float:
    """Relative RMSE sqrt(sum (A - R)^2 / sum R^2) of an image against its reference; ``a`` a
    list of independent renders of the image gives their mean squared error.

    With the per-pixel variance of the reference's mean, its expected share
    sum var_R is taken off the squared error first (the image and its reference
    are independent renders), leaving the image's own noise (0 at the least).
    """
    renders = list(a) if isinstance(a, (list, tuple)) else [a]
    if not renders:
        raise ValueError("relative_rmse needs at least one image")
    reference = np.asarray(reference, np.float64)
    w = _weights(reference, weight)
    denominator = float(np.sum(w * reference**2))
    squared = 0.0
    for image in renders:
        image = np.asarray(image, np.float64)
        if image.shape != reference.shape:
            raise ValueError(f"images differ in shape: {image.shape} and {reference.shape}")
        squared += float(np.sum(w * (image - reference) ** 2)) / len(renders)
    if denominator <= 0.0:
        return math.nan
    if reference_variance is not None:
        squared -= float(np.sum(w * np.asarray(reference_variance, np.float64)))
    return math.sqrt(max(squared, 0.0) / denominator)


def power_law(x, y) -> tuple[float, float]:
    """Least-squares (log c, k) of y = c x^k over the positive points."""
    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    keep = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    if keep.sum() < 2:
        raise ValueError("a power law needs two positive points")
    k, log_c = np.polyfit(np.log(x[keep]), np.log(y[keep]), 1)
    return float(log_c), float(k)


def time_at_noise(seconds, noise, target: float) -> tuple[float, bool]:
    """Seconds an engine needs to reach relative RMSE ``target``, on its trade curve.

    Linear interpolation in log-log between the measured (seconds, noise) points
    that bracket the target; outside them, the power law fitted to all points, or
    Monte Carlo's noise ~ time^(-1/2) where that fit does not fall.
    Returns (seconds, extrapolated).
    """
    t, e = np.asarray(seconds, np.float64), np.asarray(noise, np.float64)
    keep = (t > 0) & (e > 0) & np.isfinite(t) & np.isfinite(e)
    t, e = t[keep], e[keep]
    if len(t) < 2 or not (target > 0 and math.isfinite(target)):
        return math.nan, True
    order = np.argsort(t)
    lt, le, lg = np.log(t[order]), np.log(e[order]), math.log(target)
    for i in range(len(lt) - 1):
        lo, hi = sorted((le[i], le[i + 1]))
        if lo <= lg <= hi and le[i] != le[i + 1]:
            f = (lg - le[i]) / (le[i + 1] - le[i])
            return math.exp(lt[i] + f * (lt[i + 1] - lt[i])), False
    log_c, k = power_law(t, e)
    if k >= 0:
        # The measured points do not fall (too few samples to resolve the noise):
        # use Monte Carlo's own rate, noise ~ time^(-1/2), through the least noisy point.
        i = int(np.argmin(le))
        return math.exp(lt[i] + 2.0 * (le[i] - lg)), True
    return math.exp((lg - log_c) / k), True


def equal_noise_speedup(fast_seconds, fast_noise, other_seconds, other_noise):
    """Speed-up of the first engine over the other at equal noise: the other's time to reach
    the first engine's noise at its largest sample count, over the first engine's time there.
    Returns (speed-up, noise level, extrapolated)."""
    fast_seconds, fast_noise = list(fast_seconds), list(fast_noise)
    if not fast_noise:
        return math.nan, math.nan, True
    target = float(fast_noise[-1])
    other, extrapolated = time_at_noise(other_seconds, other_noise, target)
    return other / float(fast_seconds[-1]), target, extrapolated
