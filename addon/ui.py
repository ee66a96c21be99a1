"""Panels of the Fast Lerp engine, and the Blender/Cycles panels it shares.

The render panels are declared as data (PANELS) in the order and wording of
Cycles' Sampling, Light Paths and Performance panels; one factory turns each
declaration into a bpy Panel class.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy

ENGINE = "FAST_LERP"

# Cycles' panels that show what Fast Lerp renders (material surface, lights, world).
CYCLES_PANELS = (
    "CYCLES_PT_context_material",
    "CYCLES_MATERIAL_PT_surface",
    "CYCLES_LIGHT_PT_light",
    "CYCLES_LIGHT_PT_beam_shape",
    "CYCLES_WORLD_PT_surface",
)
# Generic panels that describe features Fast Lerp does not render.
EXCLUDED_PANELS = {"DATA_PT_camera_dof", "DATA_PT_camera_dof_aperture", "DATA_PT_falloff_curve"}


@dataclass(frozen=True)
class Prop:
    """One property row; ``owner`` is a path from the context, ``active`` a bool property of
    the same owner that greys the row out when off."""

    name: str
    text: str | None = None
    owner: str = "scene.fast_lerp"
    active: str | None = None


@dataclass(frozen=True)
class Toggle:
    """Cycles' checkbox-and-value row: ``heading`` [x] value."""

    toggle: str
    value: str
    heading: str
    owner: str = "scene.fast_lerp"


@dataclass(frozen=True)
class PanelSpec:
    name: str  # RENDER_PT_fast_lerp_<name>
    label: str
    rows: tuple = ()
    parent: str | None = None
    header: Prop | None = None  # a checkbox in the header, as Cycles' Denoise
    context: str = "render"
    closed: bool = False


_VIEWPORT = (
    Toggle("use_preview_adaptive_sampling", "preview_adaptive_threshold", "Noise Threshold"),
    Prop("preview_samples"),
    Prop("preview_adaptive_min_samples", active="use_preview_adaptive_sampling"),
)
_RENDER = (
    Toggle("use_adaptive_sampling", "adaptive_threshold", "Noise Threshold"),
    Prop("samples"),
    Prop("adaptive_min_samples", active="use_adaptive_sampling"),
    Prop("time_limit"),
)
_DENOISE = (
    Prop("denoising_input_passes", active="use_denoising"),
    Prop("denoising_prefilter", active="use_denoising"),
)
PANELS = (
    PanelSpec("sampling", "Sampling", (Prop("quality"),)),
    PanelSpec("sampling_viewport", "Viewport", _VIEWPORT, parent="sampling"),
    PanelSpec(
        "sampling_viewport_denoise",
        "Denoise",
        parent="sampling_viewport",
        header=Prop("use_preview_denoising", text=""),
        closed=True,
    ),  # fmt: skip
    PanelSpec("sampling_render", "Render", _RENDER, parent="sampling"),
    PanelSpec(
        "sampling_render_denoise",
        "Denoise",
        _DENOISE,
        parent="sampling_render",
        header=Prop("use_denoising", text=""),
    ),  # fmt: skip
    PanelSpec(
        "sampling_advanced",
        "Advanced",
        (Prop("sampler"), Prop("seed"), Prop("glossy_sampler"), Prop("light_sampler")),
        parent="sampling",
        closed=True,
    ),  # fmt: skip
    PanelSpec("light_paths", "Light Paths", (Prop("mode"),)),
    PanelSpec(
        "light_paths_max_bounces",
        "Max Bounces",
        (Prop("max_bounces"), Prop("diffuse_bounces"), Prop("glossy_bounces")),
        parent="light_paths",
    ),  # fmt: skip
    PanelSpec(
        "light_paths_clamping",
        "Clamping",
        (Prop("sample_clamp_direct"), Prop("sample_clamp_indirect")),
        parent="light_paths",
    ),  # fmt: skip
    PanelSpec("performance", "Performance", (Prop("device"), Prop("threads")), closed=True),
    PanelSpec(
        "passes",
        "Passes",
        (
            Prop("use_pass_z", owner="view_layer"),
            Prop("use_pass_normal", owner="view_layer"),
            Prop("denoising_store_passes", owner="view_layer.fast_lerp"),
        ),
        context="view_layer",
    ),  # fmt: skip
    PanelSpec(
        "passes_debug",
        "Debug",
        (Prop("pass_debug_sample_count", owner="view_layer.fast_lerp"),),
        parent="passes",
        context="view_layer",
        closed=True,
    ),  # fmt: skip
)


def _owner(context, path: str):
    owner = context
    for part in path.split("."):
        owner = getattr(owner, part)
    return owner


def _draw_row(layout, context, row) -> None:
    owner = _owner(context, row.owner)
    if isinstance(row, Toggle):
        line = layout.row(heading=row.heading, align=True)
        line.prop(owner, row.toggle, text="")
        value = line.row()
        value.active = getattr(owner, row.toggle)
        value.prop(owner, row.value, text="")
        return
    line = layout.row()
    if row.active is not None:
        line.active = getattr(owner, row.active)
    line.prop(owner, row.name, text=row.text)


class FastLerpPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    COMPAT_ENGINES = {ENGINE}
    spec: PanelSpec

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES

    def draw_header_prop(self, context):
        header = self.spec.header
        self.layout.prop(_owner(context, header.owner), header.name, text=header.text)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        col = layout.column()
        for row in self.spec.rows:
            _draw_row(col, context, row)


def _panel_class(spec: PanelSpec) -> type:
    prefix = "VIEWLAYER" if spec.context == "view_layer" else "RENDER"
    attrs = {
        "bl_label": spec.label,
        "bl_context": spec.context,
        "bl_options": {"DEFAULT_CLOSED"} if spec.closed else set(),
        "spec": spec,
    }
    if spec.parent is not None:
        attrs["bl_parent_id"] = f"{prefix}_PT_fast_lerp_{spec.parent}"
    if spec.header is not None:
        attrs["draw_header"] = FastLerpPanel.draw_header_prop
    return type(f"{prefix}_PT_fast_lerp_{spec.name}", (FastLerpPanel, bpy.types.Panel), attrs)


classes = tuple(_panel_class(spec) for spec in PANELS)

_shared_panels: list = []


def shared_panels() -> list:
    """Blender's generic render panels (as Cycles shares them) and the Cycles ones above."""
    panels = []
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if isinstance(engines, set) and "BLENDER_RENDER" in engines:
            if panel.__name__ not in EXCLUDED_PANELS:
                panels.append(panel)
    for name in CYCLES_PANELS:
        panel = getattr(bpy.types, name, None)
        if panel is not None and isinstance(getattr(panel, "COMPAT_ENGINES", None), set):
            panels.append(panel)
    return panels


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    for panel in shared_panels():
        if ENGINE not in panel.COMPAT_ENGINES:
            panel.COMPAT_ENGINES.add(ENGINE)
            _shared_panels.append(panel)


def unregister():
    for panel in _shared_panels:
        panel.COMPAT_ENGINES.discard(ENGINE)
    _shared_panels.clear()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
