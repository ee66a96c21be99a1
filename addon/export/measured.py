"""The Measured BRDF node (addon/measured.py) as the kernel's ``measured`` material.

A MERL file is read once per (path, size, modification time) and kept, so that the viewport's
re-exports reuse the table and the kernel's sampling tables built from it (MerlBRDF.block).
A node without a file, or with one that cannot be read, renders its fitted Fast Lerp proxy
(grey diffuse before a fit) with a warning naming the node and the problem.
"""

import os

import bpy

from .diagnostics import Warnings

MEASURED_IDNAME = "ShaderNodeFastLerpMeasured"
CACHE_SIZE = 4  # MERL tables kept (each ~35 MB of float64 plus the kernel's ~17 MB block)
_cache: dict = {}


def read_merl(path: str):
    """The MerlBRDF of the file at ``path`` (ValueError names the problem), cached."""
    from fastlerp_kernel import merl

    try:
        stat = os.stat(path)
    except OSError as exc:
        raise ValueError(f"MERL file {path!r} cannot be read ({exc.strerror or exc})") from None
    key = (path, stat.st_size, stat.st_mtime_ns)
    if key not in _cache:
        brdf = merl.read(path)
        while len(_cache) >= CACHE_SIZE:
            _cache.pop(next(iter(_cache)))
        _cache[key] = brdf
    return _cache[key]


def describe_measured(node, here: str, warnings: Warnings) -> dict:
    """``measured`` of the node's MERL file, else its fitted proxy with a warning."""
    proxy = {
        "type": "lerp",
        "color": [float(c) for c in node.fit_color],
        "smoothness": float(node.fit_smoothness),
    }
    if not node.filepath:
        warnings.add(f"{here}: no MERL file chosen; renders its Fast Lerp proxy")
        return proxy
    try:
        brdf = read_merl(os.path.normpath(bpy.path.abspath(node.filepath)))
    except ValueError as exc:
        warnings.add(f"{here}: {exc}; renders its Fast Lerp proxy")
        return proxy
    return {"type": "measured", "brdf": brdf}
