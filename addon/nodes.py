"""The Fast Lerp material node and its Cycles/EEVEE proxy.

The node is a ShaderNodeCustomGroup: Fast Lerp renders its Color and
Smoothness with the paper's sampler (see export/material.py); Cycles and
EEVEE evaluate its inner node tree, the proxy of calibration.py: a Diffuse BSDF
and two Multiscatter GGX Glossy BSDFs whose weights and normals (bent toward
Incoming) depend on s and on the incidence N . Incoming (Geometry node), every
column of the calibrated table a
polyline in s built from Map Range nodes, one per segment (exact at s = 0, ideal
diffuse, and at s = 1, an ideal mirror). osl/fast_lerp.osl implements the same
proxy for Cycles' OSL Script node.
"""

import bpy

from . import calibration

NODE_IDNAME = "ShaderNodeFastLerp"
# A new table gets a new name, so files keep the proxy they were made with.
PROXY_TREE_NAME = f".Fast Lerp Proxy 4 {calibration.VERSION}"


def _piecewise_linear(nodes, links, x_socket, knots, values, location):
    """Sockets computing the polyline through (knots, values) at x: values[0] plus one clamped
    Map Range per segment that changes. Returns the output socket and the nodes made."""
    made = []
    start = nodes.new("ShaderNodeValue")
    start.outputs[0].default_value = values[0]
    made.append(start)
    total = start.outputs[0]
    for a, b, va, vb in zip(knots, knots[1:], values, values[1:], strict=False):
        if vb == va:
            continue
        segment = nodes.new("ShaderNodeMapRange")
        segment.clamp = True
        links.new(x_socket, segment.inputs["Value"])
        segment.inputs["From Min"].default_value = a
        segment.inputs["From Max"].default_value = b
        segment.inputs["To Min"].default_value = 0.0
        segment.inputs["To Max"].default_value = vb - va
        add = nodes.new("ShaderNodeMath")
        add.operation = "ADD"
        links.new(total, add.inputs[0])
        links.new(segment.outputs["Result"], add.inputs[1])
        total = add.outputs["Value"]
        made += [segment, add]
    x, y = location
    for i, node in enumerate(made):
        node.location = (x + 180.0 * (i % 2), y - 140.0 * (i // 2))
        node.hide = True
    return total


def _math(nodes, links, operation, *inputs, clamp=False):
    """A Math node of ``operation`` on sockets or constants; returns its output socket."""
    node = nodes.new("ShaderNodeMath")
    node.operation = operation
    node.use_clamp = clamp
    node.hide = True
    for socket, value in zip(node.inputs, inputs, strict=False):
        if isinstance(value, (int, float)):
            socket.default_value = float(value)
        else:
            links.new(value, socket)
    return node.outputs["Value"]


def _vector_math(nodes, links, operation, *inputs):
    """A Vector Math node of ``operation`` on sockets (SCALE: a vector and its Scale);
    returns its Vector output."""
    node = nodes.new("ShaderNodeVectorMath")
    node.operation = operation
    node.hide = True
    sockets = (node.inputs[0], node.inputs["Scale"]) if operation == "SCALE" else node.inputs
    for socket, value in zip(sockets, inputs, strict=False):
        links.new(value, socket)
    return node.outputs["Vector"]


def _build_proxy_tree(name: str, table: calibration.ProxyTable) -> bpy.types.ShaderNodeTree:
    """The proxy of calibration.py as nodes: every column of ``table`` a polyline in s, the
    weights and bends clamp(a + b (1 - N . Incoming)), each glossy lobe about
    normalize(N + k Incoming), Mix Shaders weighting the three lobes."""
    tree = bpy.data.node_groups.new(name, "ShaderNodeTree")
    iface = tree.interface
    color = iface.new_socket("Color", in_out="INPUT", socket_type="NodeSocketColor")
    color.default_value = (0.8, 0.8, 0.8, 1.0)
    smoothness = iface.new_socket("Smoothness", in_out="INPUT", socket_type="NodeSocketFloat")
    smoothness.subtype = "FACTOR"
    smoothness.default_value = 0.5
    smoothness.min_value = 0.0
    smoothness.max_value = 1.0
    normal = iface.new_socket("Normal", in_out="INPUT", socket_type="NodeSocketVector")
    normal.hide_value = True
    iface.new_socket("BSDF", in_out="OUTPUT", socket_type="NodeSocketShader")

    nodes, links = tree.nodes, tree.links
    group_in = nodes.new("NodeGroupInput")
    group_out = nodes.new("NodeGroupOutput")

    s = nodes.new("ShaderNodeClamp")
    links.new(group_in.outputs["Smoothness"], s.inputs["Value"])
    column = {
        key: _piecewise_linear(
            nodes, links, s.outputs["Result"], table.knots, values, (220.0 + 440.0 * i, -600.0)
        )
        for i, (key, values) in enumerate(table.columns.items())
    }

    # An unlinked group Normal arrives as (0, 0, 0): use the shading normal then.
    geometry = nodes.new("ShaderNodeNewGeometry")
    length = nodes.new("ShaderNodeVectorMath")
    length.operation = "LENGTH"
    links.new(group_in.outputs["Normal"], length.inputs[0])
    is_linked = _math(nodes, links, "GREATER_THAN", length.outputs["Value"], 0.0)
    pick = nodes.new("ShaderNodeMix")
    pick.data_type = "VECTOR"
    sockets = {sock.identifier: sock for sock in pick.inputs}
    links.new(is_linked, sockets["Factor_Float"])
    links.new(geometry.outputs["Normal"], sockets["A_Vector"])
    links.new(group_in.outputs["Normal"], sockets["B_Vector"])
    shading_normal = next(o for o in pick.outputs if o.identifier == "Result_Vector")

    # x = 1 - mu, mu = N . Incoming clamped to [0, 1]; each weight clamp(a + b x).
    mu = nodes.new("ShaderNodeVectorMath")
    mu.operation = "DOT_PRODUCT"
    links.new(shading_normal, mu.inputs[0])
    links.new(geometry.outputs["Incoming"], mu.inputs[1])
    mu_unit = _math(nodes, links, "MAXIMUM", mu.outputs["Value"], 0.0)
    x = _math(nodes, links, "SUBTRACT", 1.0, mu_unit, clamp=True)
    diffuse_weight = _math(
        nodes, links, "MULTIPLY_ADD", column["DIFFUSE_SLOPE"], x, column["DIFFUSE_MIX"],
        clamp=True,
    )  # fmt: skip
    second_share = _math(
        nodes, links, "MULTIPLY_ADD", column["GLOSSY_2_SLOPE"], x, column["GLOSSY_2"],
        clamp=True,
    )  # fmt: skip

    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0
    links.new(group_in.outputs["Color"], diffuse.inputs["Color"])
    links.new(shading_normal, diffuse.inputs["Normal"])
    glossy = []
    for key, bend in (("ROUGHNESS", "BEND"), ("ROUGHNESS_2", "BEND_2")):
        k = _math(nodes, links, "MULTIPLY_ADD", column[f"{bend}_SLOPE"], x, column[bend],
                  clamp=True)  # fmt: skip
        toward_viewer = _vector_math(nodes, links, "SCALE", geometry.outputs["Incoming"], k)
        bent = _vector_math(nodes, links, "NORMALIZE",
                            _vector_math(nodes, links, "ADD", shading_normal, toward_viewer))  # fmt: skip
        lobe = nodes.new("ShaderNodeBsdfAnisotropic")
        lobe.distribution = "MULTI_GGX"
        links.new(group_in.outputs["Color"], lobe.inputs["Color"])
        links.new(column[key], lobe.inputs["Roughness"])
        links.new(bent, lobe.inputs["Normal"])
        glossy.append(lobe)
    glossy_mix = nodes.new("ShaderNodeMixShader")
    links.new(second_share, glossy_mix.inputs["Fac"])
    links.new(glossy[0].outputs["BSDF"], glossy_mix.inputs[1])
    links.new(glossy[1].outputs["BSDF"], glossy_mix.inputs[2])
    mix = nodes.new("ShaderNodeMixShader")
    links.new(diffuse_weight, mix.inputs["Fac"])
    links.new(glossy_mix.outputs["Shader"], mix.inputs[1])
    links.new(diffuse.outputs["BSDF"], mix.inputs[2])
    links.new(mix.outputs["Shader"], group_out.inputs["BSDF"])

    for x_index, column_nodes in enumerate(
        (
            (group_in,),
            (s, geometry, length),
            (pick, mu),
            (diffuse, *glossy),
            (glossy_mix, mix),
        )
    ):
        for y, node in enumerate(column_nodes):
            node.location = (220.0 * x_index, -180.0 * y)
    group_out.location = (220.0 * 5, 0.0)
    return tree


def proxy_tree() -> bpy.types.ShaderNodeTree:
    """The shared inner tree of every Fast Lerp node in the file (built once)."""
    return proxy_tree_of(calibration.TABLE, PROXY_TREE_NAME)


def proxy_tree_of(table: calibration.ProxyTable, name: str) -> bpy.types.ShaderNodeTree:
    """The proxy tree of ``table`` named ``name`` (built once per file; bench/calibrate.py
    renders a table it has just fitted with it)."""
    tree = bpy.data.node_groups.get(name)
    if tree is None or tree.bl_idname != "ShaderNodeTree":
        tree = _build_proxy_tree(name, table)
    return tree


class ShaderNodeFastLerp(bpy.types.ShaderNodeCustomGroup):
    """Fast Lerp BSDF: the paper's lerp between mirror and diffuse directions."""

    bl_idname = NODE_IDNAME
    bl_label = "Fast Lerp"
    bl_width_default = 160

    @classmethod
    def poll(cls, ntree):
        return ntree.bl_idname == "ShaderNodeTree"

    def init(self, context):
        self.node_tree = proxy_tree()

    def copy(self, node):
        self.node_tree = node.node_tree

    def draw_buttons(self, context, layout):
        # addon/measured.py: Color and Smoothness fitted to a MERL file
        layout.operator("fast_lerp.fit_measured", text="Fit to Measured BRDF", icon="FILEBROWSER")


def draw_add_menu(self, context):
    layout = self.layout
    layout.separator()
    op = layout.operator("node.add_node", text="Fast Lerp")
    op.type = NODE_IDNAME
    op.use_transform = True


# Add > Shader of the shader editor (Blender 4.2 to 5.0 name it so).
ADD_MENUS = ("NODE_MT_category_shader_shader",)


def register():
    bpy.utils.register_class(ShaderNodeFastLerp)
    for name in ADD_MENUS:
        menu = getattr(bpy.types, name, None)
        if menu is not None:
            menu.append(draw_add_menu)


def unregister():
    for name in ADD_MENUS:
        menu = getattr(bpy.types, name, None)
        if menu is not None:
            menu.remove(draw_add_menu)
    bpy.utils.unregister_class(ShaderNodeFastLerp)
