"""The calibrated proxy table: exact ends, the node group and the OSL shader implement it."""

import importlib
import os
import re

import numpy as np
import pytest
from conftest import ROOT


def calibration(extension):
    return importlib.import_module(f"{extension.__name__}.addon.calibration")


MATH = {
    "ADD": lambda a, b, c: a + b,
    "SUBTRACT": lambda a, b, c: a - b,
    "MAXIMUM": lambda a, b, c: max(a, b),
    "MULTIPLY_ADD": lambda a, b, c: a * b + c,
}


def evaluate(socket, s: float, mu: float) -> float:
    """The value of a float socket of the proxy tree at smoothness s and N . Incoming = mu
    (Value, Map Range, Math and Clamp nodes; the group's Smoothness input is s)."""
    if not socket.is_linked:
        return socket.default_value
    node = socket.links[0].from_node
    if node.bl_idname == "NodeGroupInput":
        return s
    if node.bl_idname == "ShaderNodeVectorMath" and node.operation == "DOT_PRODUCT":
        assert node.inputs[1].links[0].from_socket.name == "Incoming"
        return mu
    if node.bl_idname == "ShaderNodeValue":
        return node.outputs[0].default_value
    if node.bl_idname == "ShaderNodeClamp":
        return min(max(evaluate(node.inputs["Value"], s, mu), 0.0), 1.0)
    if node.bl_idname == "ShaderNodeMath" and node.operation in MATH:
        a, b, c = (evaluate(node.inputs[i], s, mu) for i in range(3))
        value = MATH[node.operation](a, b, c)
        return min(max(value, 0.0), 1.0) if node.use_clamp else value
    if node.bl_idname == "ShaderNodeMapRange":
        assert node.clamp and node.data_type == "FLOAT" and node.interpolation_type == "LINEAR"
        x = evaluate(node.inputs["Value"], s, mu)
        a, b = node.inputs["From Min"].default_value, node.inputs["From Max"].default_value
        lo, hi = node.inputs["To Min"].default_value, node.inputs["To Max"].default_value
        return lo + (hi - lo) * min(max((x - a) / (b - a), 0.0), 1.0)
    raise AssertionError(f"unexpected node {node.bl_idname} in the proxy's table")


def bend_of(glossy):
    """The bend k of a glossy lobe whose Normal is normalize(N + k Incoming): its k socket."""
    normalize = glossy.inputs["Normal"].links[0].from_node
    assert normalize.operation == "NORMALIZE"
    add = normalize.inputs[0].links[0].from_node
    assert add.operation == "ADD"
    assert add.inputs[0].links[0].from_node.bl_idname == "ShaderNodeMix"  # the shading normal
    scale = add.inputs[1].links[0].from_node
    assert scale.operation == "SCALE"
    assert scale.inputs[0].links[0].from_socket.name == "Incoming"
    return scale.inputs["Scale"]


def test_table_is_exact_at_the_ends_and_checked(extension):
    """s = 0: the Diffuse BSDF alone; s = 1: one Glossy lobe of roughness 0; at every mu."""
    cal = calibration(extension)
    for mu in (0.0, 0.3, 1.0):
        assert cal.proxy_terms(0.0, mu)[0][:2] == (1.0, "diffuse")
        assert [w for w, _, _ in cal.proxy_terms(0.0, mu)[1:]] == [0.0, 0.0]
        (wd, _, _), (w1, _, r1), (w2, _, r2) = cal.proxy_terms(1.0, mu)
        assert wd == 0.0 and w1 + w2 == 1.0 and r1 == r2 == 0.0
        assert cal.TABLE.bend(1.0, mu, 1) == cal.TABLE.bend(1.0, mu, 2) == 0.0
    assert cal.proxy_roughness(-1.0) == cal.proxy_roughness(0.0)
    for s in np.linspace(0.0, 1.0, 23):
        for mu in (0.0, 0.5, 1.0):
            weights = [w for w, _, _ in cal.proxy_terms(s, mu)]
            assert all(0.0 <= w <= 1.0 for w in weights) and sum(weights) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="from 0 to 1"):
        cal.check_table((0.0, 0.5), (1.0, 0.0))
    with pytest.raises(ValueError, match="rise strictly"):
        cal.check_table((0.0, 0.5, 0.5, 1.0), (1.0, 0.5, 0.5, 0.0))
    with pytest.raises(ValueError, match="3 values for 2 knots"):
        cal.check_table((0.0, 1.0), (1.0, 0.5, 0.0))
    with pytest.raises(ValueError, match="needs the columns"):
        cal.ProxyTable((0.0, 1.0), {"ROUGHNESS": (1.0, 0.0)})


def test_node_group_implements_the_table(fresh, extension):
    from bench.scenes import bpy_scene

    cal = calibration(extension)

    mat = bpy_scene.material("m", "fast_lerp", (0.8, 0.8, 0.8), 0.5)
    tree = bpy_scene.shader_node(mat).node_tree
    assert cal.VERSION in tree.name
    glossy = [n for n in tree.nodes if n.bl_idname == "ShaderNodeBsdfAnisotropic"]
    assert [g.distribution for g in glossy] == ["MULTI_GGX", "MULTI_GGX"]
    output = next(n for n in tree.nodes if n.bl_idname == "NodeGroupOutput")
    outer = output.inputs["BSDF"].links[0].from_node
    inner = outer.inputs[1].links[0].from_node
    assert outer.inputs[2].links[0].from_node.bl_idname == "ShaderNodeBsdfDiffuse"
    assert inner.bl_idname == "ShaderNodeMixShader"
    assert [inner.inputs[i].links[0].from_node for i in (1, 2)] == glossy
    for s in np.linspace(0.0, 1.0, 41):
        for mu in (0.0, 0.25, 0.7, 1.0):
            (wd, _, _), (w1, _, r1), (w2, _, r2) = cal.proxy_terms(s, mu)
            assert evaluate(glossy[0].inputs["Roughness"], s, mu) == pytest.approx(r1, abs=1e-6)
            assert evaluate(glossy[1].inputs["Roughness"], s, mu) == pytest.approx(r2, abs=1e-6)
            assert evaluate(outer.inputs["Fac"], s, mu) == pytest.approx(wd, abs=1e-6)
            for lobe, node in enumerate(glossy, start=1):
                k = evaluate(bend_of(node), s, mu)
                assert k == pytest.approx(cal.TABLE.bend(s, mu, lobe), abs=1e-6)
            share = w2 / (w1 + w2) if w1 + w2 > 0 else None
            if share is not None:
                assert evaluate(inner.inputs["Fac"], s, mu) == pytest.approx(share, abs=1e-6)


def test_osl_shader_carries_the_same_table(extension):
    cal = calibration(extension)
    with open(os.path.join(ROOT, "osl", "fast_lerp.osl")) as f:
        text = f.read()

    def array(name):
        values = re.search(rf"#define FAST_LERP_{name} \{{([^}}]*)\}}", text).group(1)
        return [float(v) for v in values.split(",")]

    assert int(re.search(r"#define FAST_LERP_KNOTS (\d+)", text).group(1)) == len(cal.SMOOTHNESS)
    np.testing.assert_allclose(array("SMOOTHNESS"), cal.SMOOTHNESS, atol=1e-6)
    for name in cal.COLUMNS:
        np.testing.assert_allclose(array(name), cal.TABLE.columns[name], atol=1e-6)
