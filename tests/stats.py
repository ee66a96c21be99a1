"""Statistical helpers shared by every test suite (the one such module).

Noisy results are compared with statistics, never with ad-hoc tolerances:

- ``sidak_alpha``: the per-test significance that keeps a family of tests at an
  overall significance (Sidak correction).
- ``chi2_test``: Pearson's chi-square goodness of fit of observed cell counts
  against expected ones, pooling sparse cells as pbrt-v4 and Mitsuba 3 do.
- ``integrate_cells``: the integral of a density over every cell of a 2D grid of
  rectangles, by vectorised adaptive Gauss-Legendre quadrature.
- ``DirectionGrid`` and ``chi2_directions``: cells on the sphere around an axis,
  for testing a direction sampler against its density.
- ``z_test_images``: a per-pixel two-sample Z-test of two renders (means,
  variances, sample counts) with a Sidak-corrected verdict.
- ``assert_same_image``: the per-pixel Welch t-test for a reference whose
  variance comes from a few independent renders (Cycles over seeds).
- ``relative_error`` and ``relative_rmse``: the comparison report's image
  measures (the paper's relative error; noise against a reference), written
  independently of the add-on so that tests can recompute its numbers.

Every function takes plain numpy arrays and returns a small dataclass whose
``summary()`` is meant for assertion messages.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import special
from scipy import stats as _scipy_stats

__all__ = [
    "ALPHA",
    "sidak_alpha",
    "Chi2Result",
    "chi2_test",
    "gauss_legendre",
    "CellIntegral",
    "integrate_cells",
    "DirectionGrid",
    "chi2_directions",
    "ZTestResult",
    "z_test_images",
    "assert_same_image",
    "relative_error",
    "relative_rmse",
]


# The project's stated family-wise significance level for statistical tests.
ALPHA = 0.01

# ---- multiple testing -----------------------------------------------------------


def sidak_alpha(alpha: float, n_tests: int) -> float:
    """Per-test significance so that ``n_tests`` independent tests together
    reject a true null hypothesis with probability ``alpha``:
    1 - (1 - alpha)^(1 / n_tests)."""
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must lie in (0, 1), got {alpha}")
    if n_tests < 1:
        raise ValueError(f"n_tests must be at least 1, got {n_tests}")
    # -expm1(log1p(-alpha) / n) is the same without cancellation for large n.
    return -math.expm1(math.log1p(-alpha) / n_tests)


# ---- chi-square goodness of fit ---------------------------------------------------


@dataclass
class Chi2Result:
    """Outcome of ``chi2_test``. ``failure`` is set (and ``p_value`` is 0) when a
    cell of zero expected count received samples, which no statistic excuses."""

    statistic: float
    dof: int
    p_value: float
    n_cells: int  # cells with a non-zero expected or observed count
    n_pooled_in: int  # sparse cells merged ...
    n_pooled_out: int  # ... into this many pooled cells
    failure: str | None = None

    def passed(self, alpha: float) -> bool:
        return self.failure is None and self.p_value >= alpha

    def summary(self) -> str:
        head = f"chi2 = {self.statistic:.1f}, dof = {self.dof}, p = {self.p_value:.3g}"
        pooled = f" ({self.n_pooled_in} sparse cells pooled into {self.n_pooled_out})"
        return (f"FAILED: {self.failure}; " if self.failure else "") + head + pooled


def chi2_test(observed, expected, min_expected: float = 5.0) -> Chi2Result:
    """Pearson's chi-square test of ``observed`` counts against ``expected`` ones.

    As in pbrt-v4 (``Chi2Test``) and Mitsuba 3 (``ChiSquareTest``): cells are
    visited in increasing order of expected count; cells expecting fewer than
    ``min_expected`` samples are pooled until the pool expects at least that
    many (a final short pool is merged into the last pooled cell, or counted
    alone when there is nothing to merge with); cells with nothing expected and
    nothing observed are ignored. A cell with zero expected count that received
    samples fails the test outright. The degrees of freedom are the number of
    (pooled) cells minus one: the expectations come with no fitted parameters,
    so the expected total should equal the observed total (it is not rescaled).
    """
    obs = np.asarray(observed, dtype=np.float64).ravel()
    exp = np.asarray(expected, dtype=np.float64).ravel()
    if obs.shape != exp.shape:
        raise ValueError(f"observed {obs.shape} and expected {exp.shape} differ in shape")
    if np.any(exp < 0.0) or not np.all(np.isfinite(exp)):
        raise ValueError("expected counts must be finite and non-negative")
    if np.any(obs < 0.0) or not np.all(np.isfinite(obs)):
        raise ValueError("observed counts must be finite and non-negative")

    zero = exp == 0.0
    stray = zero & (obs > 0.0)
    if np.any(stray):
        msg = (
            f"{int(obs[stray].sum())} samples in {int(stray.sum())} cells of zero "
            f"expected count (first cell {int(np.flatnonzero(stray)[0])})"
        )
        return Chi2Result(math.inf, 0, 0.0, int((~zero).sum()), 0, 0, msg)

    keep = ~zero
    obs, exp = obs[keep], exp[keep]
    order = np.argsort(exp, kind="stable")
    obs, exp = obs[order], exp[order]

    sparse = exp < min_expected
    n_sparse = int(sparse.sum())
    # Pools: consecutive runs of sparse cells (in increasing expectation), each
    # closed as soon as its expectation reaches min_expected.
    pools_obs: list[float] = []
    pools_exp: list[float] = []
    acc_o = acc_e = 0.0
    for o, e in zip(obs[:n_sparse], exp[:n_sparse], strict=True):
        acc_o += o
        acc_e += e
        if acc_e >= min_expected:
            pools_obs.append(acc_o)
            pools_exp.append(acc_e)
            acc_o = acc_e = 0.0
    if acc_e > 0.0:
        if pools_exp:
            pools_obs[-1] += acc_o
            pools_exp[-1] += acc_e
        elif n_sparse < len(exp):  # merge with the smallest regular cell
            obs = obs.copy()
            exp = exp.copy()
            obs[n_sparse] += acc_o
            exp[n_sparse] += acc_e
        else:
            pools_obs.append(acc_o)
            pools_exp.append(acc_e)
    all_obs = np.concatenate([np.asarray(pools_obs), obs[n_sparse:]])
    all_exp = np.concatenate([np.asarray(pools_exp), exp[n_sparse:]])

    statistic = float(np.sum((all_obs - all_exp) ** 2 / all_exp))
    dof = len(all_exp) - 1
    if dof < 1:
        return Chi2Result(statistic, dof, 1.0, len(exp), n_sparse, len(pools_exp))
    p_value = float(_scipy_stats.chi2.sf(statistic, dof))
    return Chi2Result(statistic, dof, p_value, len(exp), n_sparse, len(pools_exp))


# ---- adaptive cell integration ---------------------------------------------------


def gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [0, 1] (exact for degree 2 order - 1)."""
    x, w = np.polynomial.legendre.leggauss(order)
    return 0.5 * (x + 1.0), 0.5 * w


def gauss_lobatto(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Lobatto nodes and weights on [0, 1], endpoints included (exact for
    degree 2 order - 3): the interior nodes are the roots of P'_{order-1}."""
    if order < 3:
        raise ValueError("Gauss-Lobatto needs order >= 3")
    p = np.polynomial.legendre.Legendre.basis(order - 1)
    x = np.concatenate([[-1.0], np.sort(p.deriv().roots().real), [1.0]])
    w = 2.0 / (order * (order - 1) * p(x) ** 2)
    return 0.5 * (x + 1.0), 0.5 * w


@dataclass
class CellIntegral:
    """Integrals of ``integrate_cells``: ``values`` and ``error`` (nx, ny).

    ``error`` sums |fine - coarse| over the accepted rectangles of each cell:
    an estimate (and in practice a generous bound) of the error of the coarse
    rule, whereas ``values`` holds the finer, more accurate estimates.
    ``unconverged`` counts rectangles accepted at ``max_depth`` without meeting
    the tolerance, ``boundary`` those accepted at ``max_depth`` because the
    support of the integrand crosses them; both are part of ``error`` only as
    far as |fine - coarse| sees them. ``probed`` counts cells whose coarse
    integral was exactly 0 but whose probe found support (re-integrated).
    """

    values: np.ndarray
    error: np.ndarray
    unconverged: int
    evaluations: int
    depth_reached: int
    boundary: int = 0
    probed: int = 0

    def summary(self) -> str:
        return (
            f"total {self.values.sum():.6g} +- {self.error.sum():.2g}, "
            f"{self.evaluations} evaluations, depth {self.depth_reached}, "
            f"{self.unconverged} unconverged and {self.boundary} support-boundary "
            f"rectangles at the depth limit, {self.probed} probed cells"
        )


def _gl_rects(f, x0, x1, y0, y1, nodes, weights):
    """Tensor Gauss-Legendre estimates over rectangles (vectors x0..y1), and
    per rectangle whether the integrand was zero at some node and non-zero at
    some node."""
    n = len(nodes)
    dx = x1 - x0
    dy = y1 - y0
    xs = x0[:, None] + dx[:, None] * nodes[None, :]  # (m, n)
    ys = y0[:, None] + dy[:, None] * nodes[None, :]
    px = np.repeat(xs, n, axis=1).ravel()  # x varies slowest within a rectangle
    py = np.tile(ys, (1, n)).ravel()
    vals = np.asarray(f(px, py), dtype=np.float64).reshape(len(x0), n, n)
    if not np.all(np.isfinite(vals)):
        raise FloatingPointError("integrand returned a non-finite value")
    w2 = weights[:, None] * weights[None, :]
    nonzero = vals != 0.0
    est = np.einsum("mij,ij->m", vals, w2) * dx * dy
    return est, ~nonzero.all(axis=(1, 2)), nonzero.any(axis=(1, 2))


@dataclass
class _Budget:
    limit: int
    used: int = 0

    def spend(self, n: int, what: str):
        self.used += n
        if self.used > self.limit:
            raise RuntimeError(f"integrate_cells needs more than {self.limit} evaluations ({what})")


def _integrate_rects(f, cell, x0, x1, y0, y1, cell_area, n_cells, opts, budget):
    """Adaptive quadrature of rectangles that each belong to a cell; returns
    per-cell (values, error) and the counters (unconverged, boundary, depth)."""
    rule = gauss_lobatto if opts["rule"] == "lobatto" else gauss_legendre
    nodes, weights = rule(opts["order"])
    per_rect = opts["order"] ** 2
    values = np.zeros(n_cells)
    error = np.zeros(n_cells)
    budget.spend(len(cell) * per_rect, "coarse estimates")
    coarse, c_zero, c_nonzero = _gl_rects(f, x0, x1, y0, y1, nodes, weights)
    unconverged = boundary = 0
    depth = 0
    while len(cell):
        depth += 1
        xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        # children in the order (lo-lo, lo-hi, hi-lo, hi-hi)
        cx0 = np.concatenate([x0, x0, xm, xm])
        cx1 = np.concatenate([xm, xm, x1, x1])
        cy0 = np.concatenate([y0, ym, y0, ym])
        cy1 = np.concatenate([ym, y1, ym, y1])
        budget.spend(len(cx0) * per_rect, f"depth {depth}, {len(cell)} rectangles unresolved")
        child, ch_zero, ch_nonzero = _gl_rects(f, cx0, cx1, cy0, cy1, nodes, weights)
        child = child.reshape(4, -1)
        ch_zero = ch_zero.reshape(4, -1)
        ch_nonzero = ch_nonzero.reshape(4, -1)
        fine = child.sum(axis=0)
        err = np.abs(fine - coarse)
        area_frac = (x1 - x0) * (y1 - y0) / cell_area[cell]
        ok = err <= np.maximum(opts["rtol"] * np.abs(fine), opts["atol"] * area_frac)
        if opts["resolve_support"]:
            mixed = (ch_zero.any(axis=0) | c_zero) & (ch_nonzero.any(axis=0) | c_nonzero)
            ok &= ~mixed
        else:
            mixed = np.zeros_like(ok)
        if depth >= opts["max_depth"]:
            boundary += int((~ok & mixed).sum())
            unconverged += int((~ok & ~mixed).sum())
            ok[:] = True
        np.add.at(values, cell[ok], fine[ok])
        np.add.at(error, cell[ok], err[ok])
        go = ~ok
        cell = np.tile(cell[go], 4)
        x0 = np.concatenate([cx0.reshape(4, -1)[k][go] for k in range(4)])
        x1 = np.concatenate([cx1.reshape(4, -1)[k][go] for k in range(4)])
        y0 = np.concatenate([cy0.reshape(4, -1)[k][go] for k in range(4)])
        y1 = np.concatenate([cy1.reshape(4, -1)[k][go] for k in range(4)])
        coarse = child[:, go].ravel()
        c_zero = ch_zero[:, go].ravel()
        c_nonzero = ch_nonzero[:, go].ravel()
    return values, error, unconverged, boundary, depth


def integrate_cells(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x_edges,
    y_edges,
    *,
    order: int = 5,
    rule: str = "lobatto",
    rtol: float = 1e-5,
    atol: float = 1e-10,
    max_depth: int = 8,
    resolve_support: bool = True,
    probe: int = 8,
    max_evaluations: int = 20_000_000,
) -> CellIntegral:
    """Integrate f(x, y) over every cell [x_i, x_i+1] x [y_j, y_j+1] of a grid.

    ``f`` takes two 1-D arrays of coordinates and returns the integrand there;
    it is called on large batches, so it should be vectorised. Each cell starts
    as one rectangle with an ``order`` x ``order`` tensor rule estimate
    (coarse): Gauss-Lobatto by default (``rule="lobatto"``; its nodes include
    the rectangle's edges and corners, see below), or Gauss-Legendre
    (``rule="gauss"``, which never evaluates the edges, e.g. for integrands
    singular on them). A rectangle is split into four and the four estimates
    (fine) are summed. The fine sum is accepted when

        |fine - coarse| <= max(rtol * |fine|, atol * area / cell area),

    so a cell's error stays near rtol relative plus atol absolute; otherwise
    each quarter is refined in turn, down to ``max_depth`` splits (4^max_depth
    rectangles per cell at most). Kinks and jumps of the integrand are chased
    by subdivision; integrable singularities should be mapped away by the
    caller's coordinates.

    A jump can fool the test (coarse and fine both wrong by the same amount,
    e.g. a whole ring of identical cells cut by a horizon), and the commonest
    jump is the edge of the support. So with ``resolve_support`` a rectangle
    whose nodes see the integrand both zero and non-zero is always refined
    (Lobatto nodes on the edges see an edge of the support that crosses the
    rectangle unless it cuts off less than a node spacing of a corner),
    down to ``max_depth``: the error there is then about the area of the
    rectangles the edge crosses, a fraction ~2^-max_depth of the cell times the
    GL error on them. And a cell whose integral is exactly 0 is probed on a
    closed ``probe + 1`` x ``probe + 1`` lattice (edges included): if the
    integrand is non-zero anywhere on it, the cell is integrated again from
    ``probe`` x ``probe`` rectangles, so thin slivers of support are not lost
    (a sampler putting samples there would otherwise fail a chi-square test
    outright). ``probe=0`` disables it. Raises if more than
    ``max_evaluations`` integrand values would be needed.
    """
    xe = np.asarray(x_edges, dtype=np.float64)
    ye = np.asarray(y_edges, dtype=np.float64)
    if xe.ndim != 1 or ye.ndim != 1 or len(xe) < 2 or len(ye) < 2:
        raise ValueError("edges must be 1-D with at least two entries")
    if np.any(np.diff(xe) <= 0) or np.any(np.diff(ye) <= 0):
        raise ValueError("edges must increase strictly")
    if rule not in ("lobatto", "gauss"):
        raise ValueError(f"rule must be 'lobatto' or 'gauss', not {rule!r}")
    opts = dict(order=order, rule=rule, rtol=rtol, atol=atol, max_depth=max_depth)
    opts["resolve_support"] = resolve_support
    budget = _Budget(max_evaluations)
    nx, ny = len(xe) - 1, len(ye) - 1
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    cell = (ix * ny + iy).ravel()
    x0, x1 = xe[ix].ravel(), xe[ix + 1].ravel()
    y0, y1 = ye[iy].ravel(), ye[iy + 1].ravel()
    cell_area = (x1 - x0) * (y1 - y0)
    values, error, unconverged, boundary, depth = _integrate_rects(
        f, cell, x0, x1, y0, y1, cell_area, nx * ny, opts, budget
    )

    probed = 0
    zero = np.flatnonzero(values == 0.0)
    if probe > 0 and len(zero):
        t = np.linspace(0.0, 1.0, probe + 1)
        m = len(t)
        px = (x0[zero, None] + (x1 - x0)[zero, None] * t[None, :])[:, :, None]
        py = (y0[zero, None] + (y1 - y0)[zero, None] * t[None, :])[:, None, :]
        px = np.broadcast_to(px, (len(zero), m, m)).ravel()
        py = np.broadcast_to(py, (len(zero), m, m)).ravel()
        budget.spend(len(px), "zero-cell probes")
        hit = (np.asarray(f(px, py)).reshape(len(zero), m * m) != 0.0).any(axis=1)
        redo = zero[hit]
        probed = len(redo)
        if probed:
            k = np.arange(probe)
            sub_x0 = x0[redo, None] + (x1 - x0)[redo, None] * (k / probe)[None, :]
            sub_x1 = x0[redo, None] + (x1 - x0)[redo, None] * ((k + 1) / probe)[None, :]
            sub_y0 = y0[redo, None] + (y1 - y0)[redo, None] * (k / probe)[None, :]
            sub_y1 = y0[redo, None] + (y1 - y0)[redo, None] * ((k + 1) / probe)[None, :]
            rx0 = np.repeat(sub_x0, probe, axis=1).ravel()
            rx1 = np.repeat(sub_x1, probe, axis=1).ravel()
            ry0 = np.tile(sub_y0, (1, probe)).ravel()
            ry1 = np.tile(sub_y1, (1, probe)).ravel()
            rcell = np.repeat(redo, probe * probe)
            v2, e2, u2, b2, d2 = _integrate_rects(
                f, rcell, rx0, rx1, ry0, ry1, cell_area, nx * ny, opts, budget
            )
            values[redo] = v2[redo]
            error[redo] = e2[redo]
            unconverged += u2
            boundary += b2
            depth = max(depth, d2)
    return CellIntegral(
        values.reshape(nx, ny),
        error.reshape(nx, ny),
        unconverged,
        budget.used,
        depth,
        boundary,
        probed,
    )


# ---- direction histograms on the sphere -----------------------------------------


def _orthonormal_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangents t, b with (t, b, n) right-handed (Duff et al., JCGT 2017)."""
    sign = math.copysign(1.0, n[2])
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    t = np.array([1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]])
    bt = np.array([b, sign + n[1] * n[1] * a, -n[1]])
    return t, bt


@dataclass
class DirectionGrid:
    """Cells on the unit sphere in a frame around ``axis``.

    A direction at angle ``theta`` from ``axis`` and azimuth ``phi`` about it
    lies in cell (i, j) of ``n_xi`` x ``n_phi`` cells, where
    ``theta = theta_max * xi**power`` and xi in [0, 1] and phi in [0, 2 pi) are
    cut into equal bins. ``power > 1`` makes the cells shrink toward the axis,
    which is how a density singular (or very peaked) at the axis stays bounded
    in (xi, phi): p sin(theta) dtheta/dxi. Directions farther than
    ``theta_max`` from the axis fall in one extra ``outside`` cell (flat index
    n_xi * n_phi). Rings whose outer edge lies within ``cap_angle`` of the axis
    are merged into one cap cell by ``merge_cap`` (float32 directions do not
    resolve angles much below 1e-6 around an arbitrary axis).
    """

    axis: np.ndarray
    n_xi: int
    n_phi: int
    theta_max: float = math.pi
    power: float = 1.0
    cap_angle: float = 0.0
    tangent: np.ndarray = field(init=False, repr=False)
    bitangent: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        axis = np.asarray(self.axis, dtype=np.float64)
        self.axis = axis / np.linalg.norm(axis)
        if not 0.0 < self.theta_max <= math.pi:
            raise ValueError(f"theta_max must lie in (0, pi], got {self.theta_max}")
        self.tangent, self.bitangent = _orthonormal_basis(self.axis)

    @property
    def n_cells(self) -> int:
        """Grid cells plus the outside cell."""
        return self.n_xi * self.n_phi + 1

    @property
    def xi_edges(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, self.n_xi + 1)

    @property
    def phi_edges(self) -> np.ndarray:
        return np.linspace(0.0, 2.0 * math.pi, self.n_phi + 1)

    def theta(self, xi):
        return self.theta_max * np.asarray(xi, dtype=np.float64) ** self.power

    def directions(self, xi, phi) -> np.ndarray:
        """Unit directions (n, 3) at grid coordinates (xi, phi)."""
        th = self.theta(xi)
        st, ct = np.sin(th), np.cos(th)
        phi = np.asarray(phi, dtype=np.float64)
        return (
            (st * np.cos(phi))[:, None] * self.tangent
            + (st * np.sin(phi))[:, None] * self.bitangent
            + ct[:, None] * self.axis
        )

    def jacobian(self, xi) -> np.ndarray:
        """d(solid angle) / d(xi) d(phi) = sin(theta) dtheta/dxi."""
        xi = np.asarray(xi, dtype=np.float64)
        dtheta = self.theta_max * self.power * xi ** (self.power - 1.0)
        return np.sin(self.theta(xi)) * dtheta

    def angles(self, dirs) -> tuple[np.ndarray, np.ndarray]:
        """(theta, phi) of directions (n, 3) in the frame, computed in float64."""
        d = np.asarray(dirs, dtype=np.float64)
        x = d @ self.tangent
        y = d @ self.bitangent
        z = d @ self.axis
        theta = np.arctan2(np.hypot(x, y), z)
        phi = np.mod(np.arctan2(y, x), 2.0 * math.pi)
        return theta, phi

    def cell_index(self, dirs) -> np.ndarray:
        """Flat cell index of each direction; n_xi * n_phi for the outside cell."""
        theta, phi = self.angles(dirs)
        inside = theta <= self.theta_max
        xi = (np.minimum(theta, self.theta_max) / self.theta_max) ** (1.0 / self.power)
        i = np.minimum((xi * self.n_xi).astype(np.int64), self.n_xi - 1)
        j = np.minimum((phi * (self.n_phi / (2.0 * math.pi))).astype(np.int64), self.n_phi - 1)
        return np.where(inside, i * self.n_phi + j, self.n_xi * self.n_phi)

    def histogram(self, dirs) -> np.ndarray:
        """Counts per cell (n_cells,), the outside cell last."""
        return np.bincount(self.cell_index(dirs), minlength=self.n_cells).astype(np.float64)

    def integrate(self, pdf: Callable[[np.ndarray], np.ndarray], **options) -> CellIntegral:
        """Integral of a solid-angle density over each grid cell but the cap's.

        ``pdf`` takes directions (n, 3) and returns densities (n,);
        ``options`` go to ``integrate_cells``. The cap rings (``cap_rings``)
        are left at 0: the caller knows their mass otherwise (see
        ``chi2_directions``), because a density singular at the axis cannot be
        integrated there through float32 directions.
        """

        def integrand(xi, phi):
            return pdf(self.directions(xi, phi)) * self.jacobian(xi)

        k = self.cap_rings()
        part = integrate_cells(integrand, self.xi_edges[k:], self.phi_edges, **options)
        pad = np.zeros((k, self.n_phi))
        return CellIntegral(
            np.concatenate([pad, part.values]),
            np.concatenate([pad, part.error]),
            part.unconverged,
            part.evaluations,
            part.depth_reached,
            part.boundary,
            part.probed,
        )

    def integrate_outside(
        self, pdf: Callable[[np.ndarray], np.ndarray], n_theta: int = 16, **options
    ) -> CellIntegral:
        """Integral of ``pdf`` beyond theta_max (cells in theta, phi), or zeros."""
        if self.theta_max >= math.pi:
            return CellIntegral(np.zeros((1, 1)), np.zeros((1, 1)), 0, 0, 0)

        def integrand(theta, phi):
            st, ct = np.sin(theta), np.cos(theta)
            d = (
                (st * np.cos(phi))[:, None] * self.tangent
                + (st * np.sin(phi))[:, None] * self.bitangent
                + ct[:, None] * self.axis
            )
            return pdf(d) * st

        return integrate_cells(
            integrand,
            np.linspace(self.theta_max, math.pi, n_theta + 1),
            np.linspace(0.0, 2.0 * math.pi, 2 * n_theta + 1),
            **options,
        )

    @property
    def cap_edge(self) -> float:
        """Angle of the cap's outer edge (0 without a cap)."""
        return float(self.theta(self.xi_edges[self.cap_rings()]))

    def cap_rings(self) -> int:
        """How many innermost rings lie within cap_angle of the axis."""
        outer = self.theta(self.xi_edges[1:])
        return int(np.sum(outer <= self.cap_angle))

    def merge_cap(self, per_cell: np.ndarray) -> np.ndarray:
        """Per-cell values (n_cells,) with the cap rings summed into one cell."""
        k = self.cap_rings() * self.n_phi
        if k == 0:
            return np.asarray(per_cell, dtype=np.float64)
        v = np.asarray(per_cell, dtype=np.float64)
        return np.concatenate([[v[:k].sum()], v[k:]])


@dataclass
class DirectionChi2:
    """What ``chi2_directions`` found: the test, and the density's integral."""

    chi2: Chi2Result
    integral: float  # of the density over the sphere (grid + outside)
    integral_error: float  # the integrator's error estimate of it
    integration: CellIntegral
    observed: np.ndarray  # counts per (cap-merged) cell, extra cells last
    expected: np.ndarray

    def summary(self) -> str:
        return (
            f"{self.chi2.summary()}; density integrates to {self.integral:.6f} "
            f"(+- {self.integral_error:.1e}; {self.integration.summary()})"
        )


def chi2_directions(
    grid: DirectionGrid,
    dirs,
    pdf: Callable[[np.ndarray], np.ndarray],
    *,
    cap_mass: float | None = None,
    deficit_observed: int | None = None,
    extra_observed=(),
    extra_expected_mass=(),
    integrate_options: dict | None = None,
    min_expected: float = 5.0,
) -> DirectionChi2:
    """Chi-square test of sampled directions against their solid-angle density.

    ``dirs`` are the sampled directions that the density describes (all samples
    but those counted in ``deficit_observed`` and ``extra_observed``); the
    expected count of a cell is the number of samples (all of them) times the
    density's integral over the cell. ``deficit_observed`` counts samples that
    are not directions the density describes (e.g. absorbed ones): their cell
    expects the mass the density lacks, 1 - its integral (less any
    ``extra_expected_mass``). ``extra_observed`` / ``extra_expected_mass`` add
    further such cells of known mass. The outside cell's expectation is the integral beyond
    theta_max, computed separately. When the grid has a cap (``cap_rings``),
    its rings are merged into one cell whose expected mass ``cap_mass`` (the
    probability of falling within ``grid.cap_edge`` of the axis) the caller
    supplies, e.g. from an exact float64 law of the angle; ``integral`` then
    counts it too.
    """
    opts = dict(integrate_options or {})
    k = grid.cap_rings()
    if k and cap_mass is None:
        raise ValueError(f"the grid has a cap of {k} rings: cap_mass is needed")
    if not k and cap_mass is not None:
        raise ValueError("cap_mass given but the grid has no cap")
    inside = grid.integrate(pdf, **opts)
    outside = grid.integrate_outside(pdf, **opts)
    mass = np.concatenate([inside.values.ravel(), [outside.values.sum()]])
    if k:
        mass[0] = cap_mass  # the cap rings integrate to 0; merge_cap sums them
    integral = float(mass.sum())
    err = float(inside.error.sum() + outside.error.sum())
    extra_obs = np.asarray(extra_observed, dtype=np.float64).ravel()
    extra_mass = np.asarray(extra_expected_mass, dtype=np.float64).ravel()
    if extra_obs.shape != extra_mass.shape:
        raise ValueError("extra_observed and extra_expected_mass differ in length")
    if deficit_observed is not None:
        extra_obs = np.concatenate([extra_obs, [float(deficit_observed)]])
        extra_mass = np.concatenate([extra_mass, [1.0 - integral - float(extra_mass.sum())]])
    n = len(dirs) + float(extra_obs.sum())
    observed = np.concatenate([grid.merge_cap(grid.histogram(dirs)), extra_obs])
    expected = np.concatenate([grid.merge_cap(mass), np.maximum(extra_mass, 0.0)]) * n
    result = chi2_test(observed, expected, min_expected=min_expected)
    return DirectionChi2(result, integral, err, inside, observed, expected)


# ---- images: per-pixel two-sample Z-test ----------------------------------------


@dataclass
class ZTestResult:
    """Per-pixel verdict of ``z_test_images``."""

    p_values: np.ndarray  # per pixel (the shape of the inputs)
    alpha: float  # the overall significance asked for
    alpha_per_pixel: float  # its Sidak correction over n_tested pixels
    n_tested: int
    rejected: np.ndarray  # boolean mask, p < alpha_per_pixel

    @property
    def passed(self) -> bool:
        return not bool(self.rejected.any())

    @property
    def n_rejected(self) -> int:
        return int(self.rejected.sum())

    def summary(self) -> str:
        worst = np.unravel_index(int(np.argmin(self.p_values)), self.p_values.shape)
        return (
            f"{self.n_rejected} of {self.n_tested} pixels differ at overall "
            f"significance {self.alpha} (per pixel {self.alpha_per_pixel:.3g}); "
            f"smallest p = {self.p_values[worst]:.3g} at {tuple(int(i) for i in worst)}"
        )


def z_test_images(
    mean_a, var_a, n_a, mean_b, var_b, n_b, alpha: float = 0.01, exact_rtol: float = 1e-4
) -> ZTestResult:
    """Two-sample Z-test per pixel: do renders a and b have the same expectation?

    ``mean_*`` are per-pixel sample means of the per-sample estimates,
    ``var_*`` their unbiased sample variances (of one sample, not of the mean)
    and ``n_*`` the sample counts (scalars or per-pixel arrays); all broadcast
    together, so a channel axis is just another pixel axis. Under the null
    hypothesis z = (mean_a - mean_b) / sqrt(var_a / n_a + var_b / n_b) is
    standard normal (central limit theorem: use enough samples per pixel, tens
    at least, for the variance estimate to be reliable), and the two-sided
    p-value is 2 Phi(-|z|). The kernel sums samples and their squares in float32,
    so a mean carries a rounding error of up to about ``exact_rtol`` relative (sums
    of the same value over different counts round differently) and a nearly
    constant pixel's variance can cancel to zero: z's denominator therefore adds
    that rounding (``exact_rtol`` x max(1, |mean_b|)) for each side in quadrature,
    which changes nothing where the noise is larger. The verdict rejects the pixels
    with p below the Sidak-corrected significance over all pixels.

    Renders: ``RenderResult.variance`` fits ``var_*``. With ``sampler="random"`` var / n is
    the variance of the mean; with the default Owen-scrambled Sobol the mean varies less
    than var / n (tests/kernel/test_sampler.py measures it), so z is smaller than standard
    normal under the null: the test keeps its significance level, with less power.
    """
    ma, va, na, mb, vb, nb = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (mean_a, var_a, n_a, mean_b, var_b, n_b))
    )
    for name, x in (("mean_a", ma), ("var_a", va), ("mean_b", mb), ("var_b", vb)):
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{name} must be finite")
    if np.any(va < 0.0) or np.any(vb < 0.0):
        raise ValueError("variances must be non-negative")
    if np.any(na < 1) or np.any(nb < 1):
        raise ValueError("sample counts must be at least 1")
    rounding = exact_rtol * np.maximum(1.0, np.abs(mb))
    se2 = va / na + vb / nb + 2.0 * rounding**2
    z = np.abs(ma - mb) / np.sqrt(se2)
    p = special.erfc(z / math.sqrt(2.0))
    n_tested = int(p.size)
    a_px = sidak_alpha(alpha, n_tested)
    return ZTestResult(p, alpha, a_px, n_tested, p < a_px)


def assert_same_image(a, var_a, b, var_b, dof_b, *, alpha=1e-3, rel=0.01, label=""):
    """Fail when images ``a`` and ``b`` differ beyond noise.

    ``var_a`` and ``var_b`` are the variances of the per-pixel means; ``a``'s
    comes from many samples (infinite degrees of freedom), ``b``'s from
    ``dof_b + 1`` independent renders. Each pixel and channel is a Welch t-test
    at the Sidak-corrected level of family-wise ``alpha``; the image means must
    also agree within ``rel``. A pixel whose noise is below float32's rounding of its
    value (a constant background seen through the box filter) is compared as
    noiseless, within 1e-4: its t statistic would measure rounding, not bias.
    """
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    var = np.asarray(var_a, np.float64) + np.asarray(var_b, np.float64)
    exact = var <= (1e-6 * (1.0 + np.abs(b))) ** 2
    assert np.all(
        np.abs(a - b)[exact] <= 1e-4 * (1.0 + np.abs(b[exact]))
    ), f"{label}: noiseless pixels differ"
    noisy = ~exact
    t = np.abs(a - b)[noisy] / np.sqrt(var[noisy])
    vb = np.asarray(var_b, np.float64)[noisy]
    dof = np.full(vb.shape, 1e6)
    seeded = vb > 0
    dof[seeded] = np.clip(var[noisy][seeded] ** 2 * dof_b / vb[seeded] ** 2, dof_b, 1e6)
    p = 2.0 * _scipy_stats.t.sf(t, dof)
    per_test = sidak_alpha(alpha, int(noisy.sum()))
    failing = p < per_test
    worst = int(np.argmin(p)) if p.size else 0
    assert not failing.any(), (
        f"{label}: {int(failing.sum())} of {p.size} pixel channels differ beyond noise "
        f"(Sidak level {per_test:.2e}); worst: a={a[noisy][worst]:.5g} b={b[noisy][worst]:.5g} "
        f"t={t[worst]:.2f} p={p[worst]:.2e}"
    )
    mean_a, mean_b = a.mean(), b.mean()
    assert abs(mean_a - mean_b) <= rel * abs(mean_b), (
        f"{label}: image means differ by {abs(mean_a - mean_b) / abs(mean_b):.2%} "
        f"(a={mean_a:.5g}, b={mean_b:.5g}), more than {rel:.0%}"
    )


# ---- image measures of the comparison report ----------------------------------------


def relative_error(a, b, weight=None) -> float:
    """The paper's relative error sum|A - B| / sum|B| over (H, W, C) images, with an optional
    (H, W) per-pixel weight."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    w = np.ones(b.shape[:2]) if weight is None else np.asarray(weight, np.float64)
    return float((w[..., None] * np.abs(a - b)).sum() / (w[..., None] * np.abs(b)).sum())


def relative_rmse(a, reference, weight=None, reference_variance=None) -> float:
    """sqrt((sum w (A - R)^2 - sum w var_R) / sum w R^2): the noise of A against an independent
    reference R, the reference's own noise (variance of its mean per pixel) taken off; a list of
    independent renders A_k gives the mean of their squared errors."""
    renders = a if isinstance(a, (list, tuple)) else [a]
    r = np.asarray(reference, np.float64)
    w = np.ones(r.shape[:2]) if weight is None else np.asarray(weight, np.float64)
    squared = np.mean(
        [(w[..., None] * (np.asarray(x, np.float64) - r) ** 2).sum() for x in renders]
    )
    if reference_variance is not None:
        squared -= (w[..., None] * np.asarray(reference_variance, np.float64)).sum()
    return float(np.sqrt(max(squared, 0.0) / (w[..., None] * r**2).sum()))
