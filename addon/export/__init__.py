"""Blender scene -> fastlerp_kernel Scene: the only package of the add-on that reads bpy data.

One module per datablock (mesh, material, light, camera, world); this one walks
the evaluated depsgraph's object instances (collection and geometry-nodes
instances included) and exports only what renders: objects the depsgraph
evaluates for this render, and the materials their triangles use.
"""

import time
from dataclasses import dataclass

import numpy as np

from .camera import border_pixels, describe_camera, describe_film, describe_viewport
from .diagnostics import ExportError, Warnings, where
from .light import describe_light
from .material import DEFAULT_SURFACE, describe_material
from .mesh import GEOMETRY_TYPES, UNSUPPORTED_TYPES, LocalMesh, object_mesh, to_world
from .settings import RenderPass, RenderSettings, frame_range, render_passes, render_settings
from .texture import TextureTable
from .world import describe_world

__all__ = [
    "Exported",
    "ExportError",
    "RenderPass",
    "RenderSettings",
    "border_pixels",
    "describe_viewport",
    "export_scene",
    "frame_range",
    "render_passes",
    "render_settings",
]


@dataclass
class Exported:
    """A kernel scene with its settings, warnings and export statistics."""

    scene: object
    settings: RenderSettings
    warnings: list[str]
    triangles: int
    seconds: float
    texture_bytes: int = 0  # texel memory of the images sent to the kernel


class _MaterialTable:
    """Kernel material indices, each Blender material exported once, on first use,
    with the UV maps its textures read (None: the active one)."""

    def __init__(self, scene, warnings: Warnings, glossy_sampler: str = "GGX"):
        self._scene = scene
        self._warnings = warnings
        self._glossy_sampler = glossy_sampler
        self._index: dict[int, int] = {}
        self.textures = TextureTable(scene, warnings)
        self.uv_maps: dict[int, set] = {}

    def index(self, material, obj_name: str) -> int:
        key = 0 if material is None else material.original.as_pointer()
        found = self._index.get(key)
        if found is None:
            if material is None:
                description = dict(DEFAULT_SURFACE)
            else:
                description = describe_material(
                    material, obj_name, self._warnings, self.textures, self._glossy_sampler
                )
            uv_maps = _pop_uv_maps(description)
            found = self._scene.add_material(description)
            self._index[key] = found
            self.uv_maps[found] = uv_maps
        return found


def _pop_uv_maps(description: dict) -> set:
    """The UV maps a material description's texture inputs read, taken out of them."""
    found = set()
    for key, value in description.items():
        if key in ("a", "b"):
            found |= _pop_uv_maps(value)
        elif isinstance(value, dict):
            found.add(value.pop("uv_map"))
    return found


def _slot_lookup(obj, local: LocalMesh, materials: _MaterialTable) -> np.ndarray:
    """Kernel material per triangle: slot indices clamped to the last slot, as Cycles."""
    slots = [slot.material for slot in obj.material_slots]
    if not slots:
        return np.full(len(local.slots), materials.index(None, obj.name), dtype=np.uint32)
    clamped = np.clip(local.slots, 0, len(slots) - 1)
    lut = np.zeros(len(slots), dtype=np.uint32)
    for slot in np.unique(clamped):
        lut[slot] = materials.index(slots[int(slot)], obj.name)
    return lut[clamped]


def export_scene(depsgraph, viewport=None) -> Exported:
    """Export the evaluated depsgraph; ``viewport`` = (region, region_data, space_view3d)."""
    from fastlerp_kernel.scene import Scene

    start = time.perf_counter()
    blender_scene = depsgraph.scene
    warnings = Warnings()
    scene = Scene()
    if viewport is None:
        scene.camera = describe_camera(blender_scene, warnings)
        scene.film = describe_film(blender_scene.render)
    else:
        scene.camera, scene.film = describe_viewport(*viewport)
    world = getattr(depsgraph.view_layer_eval, "world_override", None)
    props = getattr(blender_scene, "fast_lerp", None)
    materials = _MaterialTable(scene, warnings, getattr(props, "glossy_sampler", "GGX"))
    scene.world = describe_world(world or blender_scene.world, warnings, materials.textures)

    local_cache: dict[int, LocalMesh | None] = {}
    triangles = 0
    for instance in depsgraph.object_instances:
        obj = instance.object
        if not instance.show_self:
            continue
        if not instance.is_instance:
            # A viewport depsgraph (operators, scripts) still holds objects hidden from render.
            hidden = (
                obj.original.hide_render if viewport is None else not obj.original.visible_get()
            )
            if hidden:
                continue
        if obj.type == "LIGHT":
            light = describe_light(obj, instance.matrix_world, warnings)
            if light is not None:
                scene.add_light(light)
            continue
        if obj.type in UNSUPPORTED_TYPES:
            warnings.add(f"{where(obj.name)}: {obj.type.lower()} objects are not rendered")
            continue
        if obj.type not in GEOMETRY_TYPES:
            continue
        uv_map = _uv_map_of(obj, materials, warnings)
        key = obj.data.as_pointer() if obj.type == "MESH" and obj.mode != "EDIT" else None
        if key is not None and (key, uv_map) in local_cache:
            local = local_cache[key, uv_map]
        else:
            local = object_mesh(obj, uv_map)
            if key is not None:
                local_cache[key, uv_map] = local
        if local is None:
            warnings.add(f"{where(obj.name)}: no faces; nothing to render")
            continue
        if uv_map is not False and local.uvs is None:
            name = "the active UV map" if uv_map is None else f"UV map {uv_map!r}"
            warnings.add(
                f"{where(obj.name)}: {name} is missing; its textures read UV (0, 0), as Cycles"
            )
        placed = to_world(local, instance.matrix_world, obj.name, warnings)
        if placed is None:
            continue
        scene.add_mesh(
            placed.vertices,
            placed.indices,
            material=_slot_lookup(obj, placed, materials),
            normals=placed.normals,
            name=obj.name,
            uvs=local.uvs,
        )
        triangles += len(placed.indices)
    return Exported(
        scene=scene,
        settings=render_settings(blender_scene),
        warnings=warnings.list(),
        triangles=triangles,
        seconds=time.perf_counter() - start,
        texture_bytes=materials.textures.bytes,
    )


def _uv_map_of(obj, materials: _MaterialTable, warnings: Warnings):
    """The one UV map the object's textured materials read (None: the active one;
    False: none read); a second one is warned about (the kernel holds one per mesh)."""
    slots = [slot.material for slot in obj.material_slots] or [None]
    wanted: set = set()
    for material in slots:
        wanted |= materials.uv_maps[materials.index(material, obj.name)]
    if not wanted:
        return False
    ordered = sorted(wanted, key=lambda n: (n is not None, n or ""))
    if len(ordered) > 1:
        warnings.add(
            f"{where(obj.name)}: textures read {len(ordered)} UV maps; all read "
            f"{'the active one' if ordered[0] is None else repr(ordered[0])}"
        )
    return ordered[0]
