"""The Fast Lerp material node and its Cycles/EEVEE proxy.

The node is a ShaderNodeCustomGroup: Fast Lerp renders its Color and
Smoothness with the paper's sampler (see export/material.py); Cycles and
EEVEE evaluate its inner node tree, the proxies of calibration.py. Cycles renders
the cap proxy (a Diffuse BSDF, a mirror and four Glossy Toon BSDFs), EEVEE the GGX
proxy (a Diffuse BSDF and two Multiscatter GGX Glossy BSDFs); their weights, sizes
and normals (bent toward Incoming) depend on s and on the incidence N . Incoming
(Geometry node), every column of the calibrated tables a polyline in s built from
Map Range nodes, one per segment (exact at s = 0, ideal diffuse, and at s = 1, an
ideal mirror). osl/fast_lerp.osl implements the cap proxy for Cycles' OSL Script
node.
"""

import math

import bpy

from . import calibration

NODE_IDNAME = "ShaderNodeFastLerp"
# A new table gets a new name, so files keep the proxy they were made with.
PROXY_TREE_NAME = f".Fast Lerp Proxy 5 {calibration.VERSION}"
# Smooth of the Light Falloff that tells Cycles from EEVEE (_is_eevee).
SMOOTH_SWITCH = 1e20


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


def _mix_vector(nodes, links, factor, a, b):
    """Mix (vector) of sockets a and b by ``factor``: a at 0, b at 1."""
    pick = nodes.new("ShaderNodeMix")
    pick.data_type = "VECTOR"
    pick.hide = True
    sockets = {sock.identifier: sock for sock in pick.inputs}
    links.new(factor, sockets["Factor_Float"])
    links.new(a, sockets["A_Vector"])
    links.new(b, sockets["B_Vector"])
    return next(o for o in pick.outputs if o.identifier == "Result_Vector")


def _line(nodes, links, a, b, x, low=0.0):
    """clamp(a + b x, low, 1) of sockets a, b and x."""
    value = _math(nodes, links, "MULTIPLY_ADD", b, x, a, clamp=True)
    return _math(nodes, links, "MAXIMUM", value, low) if low > 0.0 else value


def _bent_normal(nodes, links, normal, incoming, k):
    """normalize(normal + k incoming)."""
    toward_viewer = _vector_math(nodes, links, "SCALE", incoming, k)
    return _vector_math(nodes, links, "NORMALIZE",
                        _vector_math(nodes, links, "ADD", normal, toward_viewer))  # fmt: skip


def _sum_shaders(nodes, links, shaders):
    total = shaders[0]
    for shader in shaders[1:]:
        add = nodes.new("ShaderNodeAddShader")
        add.hide = True
        links.new(total, add.inputs[0])
        links.new(shader, add.inputs[1])
        total = add.outputs["Shader"]
    return total


def _cap_gain(nodes, links, size, ramp):
    """calibration.cap_gain(size, ramp) as Math nodes."""

    def m(op, *inputs):
        return _math(nodes, links, op, *inputs)

    outer = m("MULTIPLY", size, math.pi / 2.0)
    y = m("MULTIPLY", m("MULTIPLY", outer, ramp), 0.5)
    middle = m("SUBTRACT", outer, y)
    y2 = m("MULTIPLY", y, y)
    inner = m("MULTIPLY_ADD", y2, -1.0 / 5040.0, 1.0 / 120.0)
    one_minus_sinc = m("MULTIPLY", y2, m("SUBTRACT", 1.0 / 6.0, m("MULTIPLY", y2, inner)))
    half_sine = m("SINE", m("MULTIPLY", middle, 0.5))
    den = m("MULTIPLY_ADD", m("COSINE", middle), one_minus_sinc,
            m("MULTIPLY", m("MULTIPLY", half_sine, half_sine), 2.0))  # fmt: skip
    outer_sine = m("SINE", m("MULTIPLY", outer, 0.5))
    num = m("MULTIPLY", m("MULTIPLY", outer_sine, outer_sine), 2.0)
    return m("DIVIDE", num, den)


def _ggx_proxy(nodes, links, table, s, color, normal, incoming, x):
    """calibration.ProxyTable's BSDF (EEVEE's proxy) as nodes; returns its shader socket."""
    column = {
        key: _piecewise_linear(nodes, links, s, table.knots, values, (220.0 + 440.0 * i, -600.0))
        for i, (key, values) in enumerate(table.columns.items())
    }
    diffuse_weight = _line(nodes, links, column["DIFFUSE_MIX"], column["DIFFUSE_SLOPE"], x)
    second_share = _line(nodes, links, column["GLOSSY_2"], column["GLOSSY_2_SLOPE"], x)
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0
    links.new(color, diffuse.inputs["Color"])
    links.new(normal, diffuse.inputs["Normal"])
    glossy = []
    for key, bend in (("ROUGHNESS", "BEND"), ("ROUGHNESS_2", "BEND_2")):
        k = _line(nodes, links, column[bend], column[f"{bend}_SLOPE"], x)
        lobe = nodes.new("ShaderNodeBsdfAnisotropic")
        lobe.distribution = "MULTI_GGX"
        links.new(color, lobe.inputs["Color"])
        links.new(column[key], lobe.inputs["Roughness"])
        links.new(_bent_normal(nodes, links, normal, incoming, k), lobe.inputs["Normal"])
        glossy.append(lobe)
    glossy_mix = nodes.new("ShaderNodeMixShader")
    links.new(second_share, glossy_mix.inputs["Fac"])
    links.new(glossy[0].outputs["BSDF"], glossy_mix.inputs[1])
    links.new(glossy[1].outputs["BSDF"], glossy_mix.inputs[2])
    mix = nodes.new("ShaderNodeMixShader")
    links.new(diffuse_weight, mix.inputs["Fac"])
    links.new(glossy_mix.outputs["Shader"], mix.inputs[1])
    links.new(diffuse.outputs["BSDF"], mix.inputs[2])
    for i, node in enumerate((diffuse, *glossy, glossy_mix, mix)):
        node.location = (880.0 + 220.0 * (i // 3), -1400.0 - 180.0 * (i % 3))
    return mix.outputs["Shader"]


def _cap_proxy(nodes, links, table, s, color, normal, incoming, x):
    """calibration.CapTable's BSDF (Cycles' proxy) as nodes, each lobe's weight folded into
    its colour; returns its shader socket."""
    column = {
        key: _piecewise_linear(nodes, links, s, table.knots, values, (220.0 + 440.0 * i, 600.0))
        for i, (key, values) in enumerate(table.columns.items())
    }

    def m(op, *inputs):
        return _math(nodes, links, op, *inputs)

    def tinted(weight):
        return _vector_math(nodes, links, "SCALE", color, weight)

    diffuse_weight = _line(nodes, links, column["DIFFUSE_MIX"], column["DIFFUSE_SLOPE"], x)
    glossy_weight = m("SUBTRACT", 1.0, diffuse_weight)
    caps_weight = m("MULTIPLY", glossy_weight, m("SUBTRACT", 1.0, column["MIRROR"]))
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0
    links.new(tinted(diffuse_weight), diffuse.inputs["Color"])
    links.new(normal, diffuse.inputs["Normal"])
    mirror = nodes.new("ShaderNodeBsdfAnisotropic")
    mirror.distribution = "GGX"
    mirror.inputs["Roughness"].default_value = 0.0
    links.new(tinted(m("MULTIPLY", glossy_weight, column["MIRROR"])), mirror.inputs["Color"])
    links.new(normal, mirror.inputs["Normal"])
    lobes = [diffuse, mirror]
    for i in range(1, calibration.CAP_COUNT + 1):
        size = _line(nodes, links, column[f"CAP_{i}_SIZE"], column[f"CAP_{i}_SIZE_SLOPE"], x,
                     low=calibration.CAP_MIN_SIZE)  # fmt: skip
        ramp = column[f"CAP_{i}_RAMP"]
        k = _line(nodes, links, column[f"CAP_{i}_BEND"], column[f"CAP_{i}_BEND_SLOPE"], x)
        cap = nodes.new("ShaderNodeBsdfToon")
        cap.component = "GLOSSY"
        links.new(m("MULTIPLY", size, m("SUBTRACT", 1.0, ramp)), cap.inputs["Size"])
        links.new(m("MULTIPLY", size, ramp), cap.inputs["Smooth"])
        weight = m("MULTIPLY", m("MULTIPLY", caps_weight, column[f"CAP_{i}_SHARE"]),
                   _cap_gain(nodes, links, size, ramp))  # fmt: skip
        links.new(tinted(weight), cap.inputs["Color"])
        links.new(_bent_normal(nodes, links, normal, incoming, k), cap.inputs["Normal"])
        lobes.append(cap)
    for i, node in enumerate(lobes):
        node.location = (880.0 + 220.0 * (i // 3), 1400.0 + 180.0 * (i % 3))
    return _sum_shaders(nodes, links, [lobe.outputs["BSDF"] for lobe in lobes])


def _is_eevee(nodes, links):
    """1 in EEVEE, 0 in Cycles: a Light Falloff's Quadratic output with Strength 1 and Smooth
    SMOOTH_SWITCH is L^2 / (SMOOTH_SWITCH + L^2), about 0, in Cycles (L the ray length) and
    its Strength, 1, in EEVEE, which ignores Smooth (gpu_shader_material_light_falloff.glsl)."""
    falloff = nodes.new("ShaderNodeLightFalloff")
    falloff.inputs["Strength"].default_value = 1.0
    falloff.inputs["Smooth"].default_value = SMOOTH_SWITCH
    falloff.location = (660.0, 200.0)
    return _math(nodes, links, "GREATER_THAN", falloff.outputs["Quadratic"], 0.5)


def _build_proxy_tree(name: str, table: calibration.ProxyTable,
                      cap_table: calibration.CapTable | None) -> bpy.types.ShaderNodeTree:  # fmt: skip
    """The proxies of calibration.py as nodes: Cycles renders the cap proxy of ``cap_table``,
    EEVEE (which renders a Toon BSDF as a Diffuse one) the GGX proxy of ``table``, a Mix
    Shader on _is_eevee choosing (no cap table: the GGX proxy alone); every column a
    polyline in s."""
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

    # An unlinked group Normal arrives as (0, 0, 0): use the shading normal then.
    geometry = nodes.new("ShaderNodeNewGeometry")
    length = nodes.new("ShaderNodeVectorMath")
    length.operation = "LENGTH"
    links.new(group_in.outputs["Normal"], length.inputs[0])
    is_linked = _math(nodes, links, "GREATER_THAN", length.outputs["Value"], 0.0)
    shading_normal = _mix_vector(nodes, links, is_linked, geometry.outputs["Normal"],
                                 group_in.outputs["Normal"])  # fmt: skip

    # x = 1 - mu, mu = N . Incoming clamped to [0, 1].
    mu = nodes.new("ShaderNodeVectorMath")
    mu.operation = "DOT_PRODUCT"
    links.new(shading_normal, mu.inputs[0])
    links.new(geometry.outputs["Incoming"], mu.inputs[1])
    mu_unit = _math(nodes, links, "MAXIMUM", mu.outputs["Value"], 0.0)
    x = _math(nodes, links, "SUBTRACT", 1.0, mu_unit, clamp=True)

    inputs = (s.outputs["Result"], group_in.outputs["Color"], shading_normal,
              geometry.outputs["Incoming"], x)  # fmt: skip
    eevee = _ggx_proxy(nodes, links, table, *inputs)
    if cap_table is None:
        links.new(eevee, group_out.inputs["BSDF"])
    else:
        choose = nodes.new("ShaderNodeMixShader")
        links.new(_is_eevee(nodes, links), choose.inputs["Fac"])
        links.new(_cap_proxy(nodes, links, cap_table, *inputs), choose.inputs[1])
        links.new(eevee, choose.inputs[2])
        links.new(choose.outputs["Shader"], group_out.inputs["BSDF"])
        choose.location = (220.0 * 9, 0.0)

    for x_index, column_nodes in enumerate(((group_in,), (s, geometry, length), (mu,))):
        for y, node in enumerate(column_nodes):
            node.location = (220.0 * x_index, -180.0 * y)
    group_out.location = (220.0 * 10, 0.0)
    return tree


def proxy_tree() -> bpy.types.ShaderNodeTree:
    """The shared inner tree of every Fast Lerp node in the file (built once)."""
    return proxy_tree_of(calibration.TABLE, PROXY_TREE_NAME)


def proxy_tree_of(table: calibration.ProxyTable, name: str,
                  cap_table: calibration.CapTable | None = calibration.CAP_TABLE,
                  ) -> bpy.types.ShaderNodeTree:  # fmt: skip
    """The proxy tree of ``table`` (EEVEE's) and ``cap_table`` (Cycles') named ``name``, built
    once per file; with ``cap_table`` None the GGX proxy of ``table`` alone, in both engines
    (bench/calibrate.py and bench/proxy_accuracy.py render GGX tables with Cycles so)."""
    tree = bpy.data.node_groups.get(name)
    if tree is None or tree.bl_idname != "ShaderNodeTree":
        tree = _build_proxy_tree(name, table, cap_table)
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
