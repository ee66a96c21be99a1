"""The Measured BRDF node (addon/measured.py) as the kernel's ``measured`` material.

The file is read through fastlerp_kernel.merl.as_brdf, which keeps the last files read by
path, size and modification time, so that the viewport's re-exports reuse the table and the
sampling tables built from it. A node without a file, or with one that cannot be read,
renders its fitted Fast Lerp proxy (grey diffuse before a fit) with a warning naming the node
and the problem.
"""

import os

import bpy

from .diagnostics import Warnings

MEASURED_IDNAME = "ShaderNodeFastLerpMeasured"


def describe_measured(node, here: str, warnings: Warnings) -> dict:
    """``measured`` of the node's MERL file, else its fitted proxy with a warning."""
    from fastlerp_kernel import merl

    proxy = {
        "type": "lerp",
        "color": [float(c) for c in node.fit_color],
        "smoothness": float(node.fit_smoothness),
    }
    if not node.filepath:
        warnings.add(f"{here}: no MERL file chosen; renders its Fast Lerp proxy")
        return proxy
    path = os.path.normpath(bpy.path.abspath(node.filepath))
    try:
        brdf = merl.as_brdf("File", path)
    except ValueError as exc:
        warnings.add(f"{here}: {exc}; renders its Fast Lerp proxy")
        return proxy
    return {"type": "measured", "brdf": brdf}
