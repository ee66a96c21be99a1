"""Export: only what renders, as the kernel's scene description, with warnings for the rest."""

import math

import bpy
import numpy as np
import pytest


@pytest.fixture
def export(extension):
    return extension.addon.export


def exported(export):
    return export.export_scene(bpy.context.evaluated_depsgraph_get())


def test_modifiers_applied_and_normals_by_shading(fresh, export):
    scene = fresh.empty_scene()
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    flat = fresh.add_mesh_object("Flat", "cube", smooth=False)
    flat.modifiers.new("Subdivision", "SUBSURF").levels = 1
    fresh.add_mesh_object("Smooth", "uv_sphere", location=(3, 0, 0))
    sharp = fresh.add_mesh_object("Sharp", "cylinder", location=(-3, 0, 0))
    sharp.data.set_sharp_from_angle(angle=math.radians(30))
    out = exported(export)
    meshes = {m.name: m for m in out.scene.meshes}
    assert len(meshes["Flat"].indices) == 6 * 4 * 2  # one subdivision level, triangulated
    assert meshes["Flat"].normals is None
    assert meshes["Smooth"].normals is not None
    assert len(meshes["Smooth"].vertices) == len(bpy.data.objects["Smooth"].data.vertices)
    split = meshes["Sharp"]
    assert len(split.vertices) > len(bpy.data.objects["Sharp"].data.vertices)  # rims split
    assert out.triangles == sum(len(m.indices) for m in meshes.values())
    assert scene.render.engine  # the scene is untouched


def test_world_space_and_instances(fresh, export):
    fresh.empty_scene()
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    collection = bpy.data.collections.new("Props")
    cube = fresh.add_mesh_object("Prop", "cube", smooth=False, size=1.0)
    bpy.context.scene.collection.objects.unlink(cube)
    collection.objects.link(cube)
    for i in range(3):
        instance = bpy.data.objects.new(f"Instance{i}", None)
        instance.instance_type = "COLLECTION"
        instance.instance_collection = collection
        instance.location = (4.0 * i, 0.0, 0.0)
        bpy.context.scene.collection.objects.link(instance)
    plane = fresh.add_mesh_object("Scatter", "plane", smooth=False, size=2.0, location=(0, 0, 5))
    group = plane.modifiers.new("Instances", "NODES")
    tree = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes = tree.nodes
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    on_points = nodes.new("GeometryNodeInstanceOnPoints")
    cone = nodes.new("GeometryNodeMeshCone")
    tree.links.new(group_in.outputs[0], on_points.inputs["Points"])
    tree.links.new(cone.outputs["Mesh"], on_points.inputs["Instance"])
    tree.links.new(on_points.outputs[0], group_out.inputs[0])
    group.node_group = tree
    out = exported(export)
    props = [m for m in out.scene.meshes if m.name == "Prop"]
    assert len(props) == 3
    centres = sorted(float(m.vertices[:, 0].mean()) for m in props)
    np.testing.assert_allclose(centres, [0.0, 4.0, 8.0], atol=1e-5)
    cones = [m for m in out.scene.meshes if abs(float(m.vertices[:, 2].mean()) - 5.0) < 1.5]
    assert len(cones) == 4  # one cone on each corner of the plane


def test_hidden_objects_and_unused_materials_skipped(fresh, export):
    fresh.empty_scene()
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    used = fresh.material("Used", "diffuse", (0.1, 0.2, 0.3))
    fresh.material("Unused", "diffuse")
    hidden_mat = fresh.material("OnHidden", "diffuse")
    fresh.add_mesh_object("Shown", "cube", used, smooth=False)
    hidden = fresh.add_mesh_object("Hidden", "cube", hidden_mat, location=(3, 0, 0))
    hidden.hide_render = True
    out = exported(export)
    assert [m.name for m in out.scene.meshes] == ["Shown"]
    assert [m.get("name") for m in out.scene.materials] == ["Used"]
    np.testing.assert_allclose(out.scene.materials[0]["color"], [0.1, 0.2, 0.3], atol=1e-6)


def test_per_face_materials(fresh, export):
    fresh.empty_scene()
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    red = fresh.material("Red", "diffuse", (1, 0, 0))
    gloss = fresh.material("Gloss", "glossy", (0, 1, 0), 0.0)
    cube = fresh.add_mesh_object("Cube", "cube", red, smooth=False)
    cube.data.materials.append(gloss)
    for face in cube.data.polygons:
        face.material_index = 1 if face.index < 2 else 0
    out = exported(export)
    mesh = out.scene.meshes[0]
    kinds = [out.scene.materials[i]["type"] for i in mesh.material]
    assert kinds.count("ggx") == 4 and kinds.count("diffuse") == 8
    assert out.warnings == []


def test_camera_lights_world_in_cycles_units(fresh, export):
    scene = fresh.empty_scene(64, 32)
    cam = fresh.add_camera((1, -6, 2), (0, 0, 0), lens=42.0)
    cam.data.sensor_fit = "VERTICAL"
    cam.data.shift_x = 0.1
    cam.scale = (2, 2, 2)
    fresh.set_world(scene.world, (0.2, 0.3, 0.4), 2.0)
    point = fresh.add_light("POINT", (1, 2, 3), energy=100.0, shadow_soft_size=0.25)
    point.data.exposure = 1.0
    fresh.add_light("SPOT", (0, 0, 3), energy=50.0, spot_size=math.radians(40), spot_blend=0.2)
    fresh.add_light("SUN", (0, 0, 9), (math.radians(90), 0, 0), energy=3.0, angle=0.1)
    area = fresh.add_light("AREA", (0, 0, 4), energy=10.0, shape="RECTANGLE", size=2.0, size_y=0.5)
    area.scale = (1.5, 2.0, 1.0)
    out = exported(export)
    camera = out.scene.camera
    assert camera["lens"] == pytest.approx(42.0) and camera["sensor_fit"] == "VERTICAL"
    assert camera["shift_x"] == pytest.approx(0.1)
    np.testing.assert_allclose(np.linalg.norm(np.asarray(camera["matrix"])[:3, :3], axis=0), 1)
    assert out.scene.film == {"width": 64, "height": 32, "border": [0.0, 0.0, 1.0, 1.0]}
    assert out.scene.world == {"color": pytest.approx([0.2, 0.3, 0.4]), "strength": 2.0}
    lights = {li["type"]: li for li in out.scene.lights}
    assert lights["point"]["power"] == pytest.approx(100.0)
    assert lights["point"]["color"] == pytest.approx([2.0, 2.0, 2.0])  # 2^exposure
    assert lights["point"]["radius"] == pytest.approx(0.25)
    assert lights["spot"]["spot_size"] == pytest.approx(math.radians(40))
    assert lights["spot"]["direction"] == pytest.approx([0, 0, -1], abs=1e-6)
    assert lights["sun"]["strength"] == pytest.approx(3.0)
    assert lights["sun"]["direction"] == pytest.approx([0, 1, 0], abs=1e-6)
    assert lights["area"]["size_x"] == pytest.approx(3.0)
    assert lights["area"]["size_y"] == pytest.approx(1.0)
    assert out.warnings == []


def test_border_is_blenders(fresh, export):
    scene = fresh.empty_scene(40, 20)
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    scene.render.use_border = True
    scene.render.border_min_x, scene.render.border_max_x = 0.25, 0.75
    scene.render.border_min_y, scene.render.border_max_y = 0.5, 1.0
    out = exported(export)
    assert out.scene.film["border"] == [0.25, 0.5, 0.75, 1.0]
    assert export.border_pixels(out.scene.film) == (10, 10, 30, 20)


def test_no_camera_is_a_clear_error(fresh, export):
    fresh.empty_scene()
    fresh.add_mesh_object("Cube", "cube")
    with pytest.raises(export.ExportError, match="no active camera"):
        exported(export)


def test_unsupported_node_warns_once_and_falls_back(fresh, export):
    fresh.empty_scene()
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    mat = bpy.data.materials.new("Toon")
    nodes = mat.node_tree.nodes
    for node in list(nodes):
        nodes.remove(node)
    output = nodes.new("ShaderNodeOutputMaterial")
    toon = nodes.new("ShaderNodeBsdfToon")
    toon.inputs["Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    mat.node_tree.links.new(toon.outputs[0], output.inputs["Surface"])
    textured = fresh.material("Textured", "diffuse")
    noise = textured.node_tree.nodes.new("ShaderNodeTexNoise")
    diffuse = textured.node_tree.nodes["Diffuse BSDF"]
    textured.node_tree.links.new(noise.outputs["Color"], diffuse.inputs["Color"])
    for i in range(2):
        fresh.add_mesh_object(f"Toony{i}", "cube", mat, location=(3 * i, 0, 0))
    fresh.add_mesh_object("Noisy", "cube", textured, location=(0, 3, 0))
    out = exported(export)
    toon_warnings = [w for w in out.warnings if "Toon" in w]
    assert len(toon_warnings) == 1, out.warnings
    assert 'object "Toony0"' in toon_warnings[0] and 'material "Toon"' in toon_warnings[0]
    assert 'node "Toon BSDF"' in toon_warnings[0]
    texture_warnings = [w for w in out.warnings if "Noise Texture" in w]
    assert len(texture_warnings) == 1 and 'material "Textured"' in texture_warnings[0]
    materials = {m["name"]: m for m in out.scene.materials}
    assert materials["Toon"] == {
        "type": "diffuse", "color": pytest.approx([0.2, 0.4, 0.6]), "name": "Toon",
    }  # fmt: skip
    assert materials["Textured"]["type"] == "diffuse"


def test_unsupported_node_renders_its_fallback(fresh):
    scene = fresh.sphere_scene("world", 16, 16)
    mat = bpy.data.materials["Diffuse"]
    nodes = mat.node_tree.nodes
    lerp = next(n for n in nodes if n.bl_idname == "ShaderNodeFastLerp")
    toon = nodes.new("ShaderNodeBsdfToon")
    mat.node_tree.links.new(toon.outputs[0], nodes["Material Output"].inputs["Surface"])
    nodes.remove(lerp)
    image, _ = fresh.fast_lerp_render(scene, 4, 1)
    record = fresh.session_module().LAST_RENDER
    assert record.error is None and np.all(np.isfinite(image))
    assert any("Toon BSDF" in w for w in record.warnings), record.warnings


def test_principled_mapping(fresh, export):
    fresh.empty_scene()
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    metal = bpy.data.materials.new("Metal")
    principled = metal.node_tree.nodes["Principled BSDF"]
    principled.inputs["Metallic"].default_value = 1.0
    principled.inputs["Roughness"].default_value = 0.3
    principled.inputs["Base Color"].default_value = (0.9, 0.6, 0.2, 1.0)
    plastic = bpy.data.materials.new("Plastic")
    plastic.node_tree.nodes["Principled BSDF"].inputs["Coat Weight"].default_value = 0.5
    fresh.add_mesh_object("A", "cube", metal)
    fresh.add_mesh_object("B", "cube", plastic, location=(3, 0, 0))
    out = exported(export)
    materials = {m["name"]: m for m in out.scene.materials}
    assert materials["Metal"]["type"] == "metal" and materials["Metal"]["multiscatter"]
    assert materials["Metal"]["roughness"] == pytest.approx(0.3)
    assert materials["Plastic"]["type"] == "dielectric"
    assert materials["Plastic"]["ior"] == pytest.approx(1.5)  # Blender 4.x+'s default
    assert [w for w in out.warnings if "Coat Weight" in w]
