"""Fast Lerp kernel: the sampler of Liu Chenghao (2018), the GGX reference and a path tracer.

The public API, from its modules:

- ``sampling``: the samplers and their densities on the CPU (``sample_lerp``, ``lerp_pdf``, ...);
- ``scene``: ``Scene`` and ``Mesh``, the scene description, with its file (``scene_file``);
- ``render``: ``render`` and ``prepare``, their results and limits (``MAX_SAMPLES``);
- ``vulkan``: the Vulkan backend (devices, backend names, the samplers on a device).
- ``lights``: the kernel's light functions over arrays of queries (``light_records``), on
  the CPU or a Vulkan device.
- ``merl``: measured BRDFs in the MERL format (read, write, tabulate analytic ones),
  rendered by the ``measured`` material.

Every function validates its arguments and raises ``ValueError`` naming the
argument at fault; none returns NaN for valid input.
"""

from __future__ import annotations

from .lights import light_records
from .merge import merge_results
from .packing import SAMPLERS
from .render import (
    MAX_BOUNCES,
    MAX_SAMPLES,
    Prepared,
    ProgressUpdate,
    RenderResult,
    prepare,
    render,
)
from .sampling import (
    LOBE_GGX,
    LOBE_LERP,
    SAMPLE_DELTA,
    SAMPLE_IMPLICIT,
    SAMPLE_REFLECT,
    ggx_eval,
    ggx_pdf,
    lerp_pdf,
    sample_ggx,
    sample_lerp,
    sample_records,
    sampler_uniforms,
    uniform_hash,
)
from .scene import Mesh, Scene
from .vulkan import select_backend, vulkan_devices

__all__ = [
    "Scene",
    "Mesh",
    "render",
    "merge_results",
    "light_records",
    "prepare",
    "Prepared",
    "RenderResult",
    "ProgressUpdate",
    "MAX_SAMPLES",
    "MAX_BOUNCES",
    "SAMPLERS",
    "sampler_uniforms",
    "sample_records",
    "sample_lerp",
    "lerp_pdf",
    "sample_ggx",
    "ggx_pdf",
    "ggx_eval",
    "uniform_hash",
    "vulkan_devices",
    "select_backend",
    "LOBE_LERP",
    "LOBE_GGX",
    "SAMPLE_REFLECT",
    "SAMPLE_DELTA",
    "SAMPLE_IMPLICIT",
]
