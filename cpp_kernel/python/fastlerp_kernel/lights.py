"""The kernel's light functions over arrays of queries, on the CPU or a Vulkan device.

``light_records`` asks a prepared scene's lights what NEE and MIS ask them during a
render (include/fastlerp/lights.h, through light_api.h's ``light_record``): the CPU
runs the shared headers in C++, a Vulkan backend in ``light_parity.comp`` over the
scene's upload, so that the records of the two compare one to one. Lights are
numbered in the kernel's order (infinite lights first, then the other analytic
lights, then the emissive triangles; ``Prepared.core.light_count`` of them).

The ops and the record fields each returns (arrays of the query count):

- ``"sample"``: ``light_sample(x, n, v)``, NEE's sample (the light picked with
  ``v[:, 0]``, sampled with ``v[:, 1:]``): ``wi``, ``dist``, ``radiance``, ``pdf`` (with
  the pick), ``valid``, ``delta``, and the pick: ``index``, ``pmf``, ``pmf_of_index``;
- ``"sample_one"``: light ``light`` sampled from ``x`` with ``v[:, :2]``, no pick: the
  same six sample fields;
- ``"pick"``: ``light_pick(x, n, v[:, 0])``: ``index``, ``pmf``, ``pmf_of_index``;
- ``"pick_pmf"``: ``light_pick_pmf(light, x, n)``: ``pmf``;
- ``"hit_one"``: what the ray ``x + t v`` sees of light ``light``: ``t`` (< 0: missed),
  ``pdf`` (sampling it from ``x``, without the pick), ``radiance``;
- ``"intersect"``: ``light_intersect``, the points and areas that the ray meets before
  ``tmax``: ``radiance``;
- ``"background"``: ``light_background``, the world and suns along an escaped ray:
  ``radiance``.
``use_mis`` and ``camera_ray`` are those of the last two.
"""

from __future__ import annotations

import numpy as np

from . import _core
from ._checks import FLOAT32_MAX, MAX_COUNT, choice, real, real_array, unit_directions
from .layout import dtype
from .packing import LIGHT_SAMPLERS, frame_params
from .render import Prepared
from .vulkan import DEFAULT_TIMEOUT_S, select_backend

LIGHT_OPS = dict(_core.LIGHT_OPS)  # name: FL_LIGHT_OP_* (light_api.h)
LIGHT_TYPES = dict(_core.LIGHT_TYPES)  # name: FL_LIGHT_* (layout.h)
QUERY_DTYPE = dtype("LightQuery")
_ONE_LIGHT_OPS = ("sample_one", "pick_pmf", "hit_one")
_SAMPLING_OPS = ("sample", "sample_one", "pick")


def _rows(name: str, value, count: int) -> np.ndarray:
    arr = real_array(name, value, (None, 3))
    if count >= 0 and len(arr) != count:
        raise ValueError(f"{name} must have {count} rows like x, got {len(arr)}")
    return arr


def _per_query(name: str, value, count: int, lo: float, hi: float) -> np.ndarray:
    """A number for every query: one for all, or an array of count."""
    if np.ndim(value) == 0:
        return np.full(count, real(name, value, lo, hi))
    arr = real_array(name, value, (count,))
    if np.any((arr < lo) | (arr > hi)):
        raise ValueError(f"{name} must lie in [{lo}, {hi}]")
    return arr


def _lights(value, count: int, light_count: int) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value), (count,)) if np.ndim(value) == 0 else value
    arr = np.asarray(arr)
    if arr.shape != (count,) or arr.dtype.kind not in "iu":
        raise ValueError(
            f"light must be an integer or {count} integers, got {arr.dtype} {arr.shape}"
        )
    if light_count == 0 or np.any((arr < 0) | (arr >= light_count)):
        raise ValueError(f"light must index the scene's {light_count} lights")
    return arr


def light_queries(prepared: Prepared, op: str, x, n=None, v=None, *, light=0, tmax=None,
                  bsdf_pdf=0.0, use_mis=False, camera_ray=False) -> np.ndarray:  # fmt: skip
    """The checked queries of ``light_records`` as packed LightQuery rows."""
    x = _rows("x", x, -1)
    count = len(x)
    if not 0 < count <= MAX_COUNT:
        raise ValueError(f"x must have 1 to {MAX_COUNT} rows, got {count}")
    q = np.zeros(count, QUERY_DTYPE)
    q["x"] = x
    q["n"] = [0.0, 0.0, 1.0] if n is None else unit_directions("n", _rows("n", n, count))
    if v is None:
        raise ValueError(f"op {op!r} needs v (uniforms or ray directions), one row per x")
    if op in _SAMPLING_OPS:
        u = _rows("v", v, count)
        if np.any((u < 0) | (u >= 1)):
            raise ValueError("v: uniforms must lie in [0, 1)")
        q["v"] = u
    else:
        q["v"] = unit_directions("v", _rows("v", v, count))
    if op in _ONE_LIGHT_OPS:
        q["light"] = _lights(light, count, int(prepared.core.light_count))
    q["tmax"] = _per_query("tmax", FLOAT32_MAX if tmax is None else tmax, count, 0.0, FLOAT32_MAX)
    q["bsdf_pdf"] = _per_query("bsdf_pdf", bsdf_pdf, count, 0.0, FLOAT32_MAX)
    q["flags"] = (_core.LIGHT_QUERY_MIS if use_mis else 0) | (
        _core.LIGHT_QUERY_CAMERA if camera_ray else 0
    )
    return q


def light_records(prepared: Prepared, op: str, x, n=None, v=None, *, light=0, tmax=None,
                  bsdf_pdf=0.0, use_mis=False, camera_ray=False, light_sampler="tree",
                  backend="cpu", timeout_s=DEFAULT_TIMEOUT_S) -> dict:  # fmt: skip
    """The records of ``op`` (the module doc) for queries at the points ``x`` (count, 3)
    with shading normals ``n`` (count, 3; default +z) and ``v`` (count, 3), the uniforms
    of a sampling op or the ray directions of the others; ``light`` an index or one per
    query, ``tmax`` and ``bsdf_pdf`` a number or one per query. ``light_sampler`` is the
    render's ("tree" or "power"); ``backend`` "cpu" or a Vulkan backend name
    (``select_backend``)."""
    if not isinstance(prepared, Prepared):
        raise ValueError(
            f"prepared must be a fastlerp_kernel.Prepared, got {type(prepared).__name__}"
        )
    op = choice("op", op, tuple(LIGHT_OPS))
    light_sampler = choice("light_sampler", light_sampler, tuple(LIGHT_SAMPLERS))
    q = light_queries(prepared, op, x, n, v, light=light, tmax=tmax, bsdf_pdf=bsdf_pdf,
                      use_mis=use_mis, camera_ray=camera_ray)  # fmt: skip
    frame = frame_params(prepared.scene, {"max_bounces": 0}, "nee", 0, light_sampler,
                         total_samples=1)  # fmt: skip
    frame_bytes = np.frombuffer(frame.tobytes(), np.uint8)
    query_bytes = q.view(np.uint8)
    resolved = select_backend(backend)
    if resolved == "cpu":
        return prepared.core.light_records(frame_bytes, LIGHT_OPS[op], query_bytes)
    timeout_s = real("timeout_s", timeout_s, 0.0, lo_open=True)
    device = int(resolved.split(":")[1])
    return prepared.core.light_records_vulkan(
        device, frame_bytes, LIGHT_OPS[op], query_bytes, timeout_s
    )
