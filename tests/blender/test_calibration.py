"""The calibrated proxy tables: exact ends, the node group and the OSL shader implement them."""

import importlib
import math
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
    "MULTIPLY": lambda a, b, c: a * b,
    "DIVIDE": lambda a, b, c: a / b,
    "SINE": lambda a, b, c: math.sin(a),
    "COSINE": lambda a, b, c: math.cos(a),
}


class TreeValues:
    """The values of the float sockets of a proxy tree at smoothness s and N . Incoming = mu
    (Value, Map Range, Math and Clamp nodes; the group's Smoothness input is s). Links are
    looked up in one map (a socket's ``links`` scans the whole tree) and each node output
    is computed once per (s, mu): the cap sizes and gains share their table columns."""

    def __init__(self, tree):
        self.links = {(link.to_node.name, link.to_socket.identifier): link for link in tree.links}
        self.at(0.0, 1.0)

    def at(self, s: float, mu: float) -> "TreeValues":
        self.s, self.mu, self.memo = s, mu, {}
        return self

    def __call__(self, socket) -> float:
        if not socket.is_linked:
            return socket.default_value
        link = self.links[(socket.node.name, socket.identifier)]
        key = (link.from_node.name, link.from_socket.identifier)
        if key not in self.memo:
            self.memo[key] = self._output(link.from_node)
        return self.memo[key]

    def _output(self, node) -> float:
        if node.bl_idname == "NodeGroupInput":
            return self.s
        if node.bl_idname == "ShaderNodeVectorMath" and node.operation == "DOT_PRODUCT":
            assert node.inputs[1].links[0].from_socket.name == "Incoming"
            return self.mu
        if node.bl_idname == "ShaderNodeValue":
            return node.outputs[0].default_value
        if node.bl_idname == "ShaderNodeClamp":
            return min(max(self(node.inputs["Value"]), 0.0), 1.0)
        if node.bl_idname == "ShaderNodeMath" and node.operation in MATH:
            value = MATH[node.operation](*(self(node.inputs[i]) for i in range(3)))
            return min(max(value, 0.0), 1.0) if node.use_clamp else value
        if node.bl_idname == "ShaderNodeMapRange":
            assert node.clamp and node.data_type == "FLOAT" and node.interpolation_type == "LINEAR"
            x = self(node.inputs["Value"])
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


def halves(tree):
    """(cap half's shader node, GGX half's shader node) of the proxy tree: the Mix Shader at
    its output picks the first in Cycles, the second in EEVEE (its factor the Light Falloff
    switch)."""
    output = next(n for n in tree.nodes if n.bl_idname == "NodeGroupOutput")
    choose = output.inputs["BSDF"].links[0].from_node
    assert choose.bl_idname == "ShaderNodeMixShader"
    switch = choose.inputs["Fac"].links[0].from_node
    assert switch.operation == "GREATER_THAN"
    falloff = switch.inputs[0].links[0].from_node
    assert falloff.bl_idname == "ShaderNodeLightFalloff"
    assert falloff.inputs["Smooth"].default_value >= 1e20
    return choose.inputs[1].links[0].from_node, choose.inputs[2].links[0].from_node


def summed(node):
    """The shader nodes an Add Shader chain sums."""
    if node.bl_idname != "ShaderNodeAddShader":
        return [node]
    return summed(node.inputs[0].links[0].from_node) + summed(node.inputs[1].links[0].from_node)


def colour_weight(node):
    """The weight w of a lobe whose Color is the group's Color scaled by w: its w socket."""
    scale = node.inputs["Color"].links[0].from_node
    assert scale.operation == "SCALE"
    assert scale.inputs[0].links[0].from_node.bl_idname == "NodeGroupInput"
    return scale.inputs["Scale"]


def test_cap_table_is_exact_at_the_ends_and_its_gain_gives_albedo_1(extension):
    """s = 0: the Diffuse BSDF alone; s = 1: the mirror alone; between them the weights sum to
    1 once each cap's gain is undone; a cap scaled by cap_gain reflects all it receives."""
    cal = calibration(extension)
    table = cal.CAP_TABLE
    for mu in (0.0, 0.3, 1.0):
        assert [(w, kind) for w, kind, _ in table.terms(0.0, mu)][:2] == [(1.0, "diffuse"),
                                                                           (0.0, "mirror")]  # fmt: skip
        assert [w for w, _, _ in table.terms(0.0, mu)[2:]] == [0.0] * cal.CAP_COUNT
        assert [w for w, _, _ in table.terms(1.0, mu)[:2]] == [0.0, 1.0]
        assert [w for w, _, _ in table.terms(1.0, mu)[2:]] == [0.0] * cal.CAP_COUNT
    for s in np.linspace(0.0, 1.0, 23):
        for mu in (0.0, 0.5, 1.0):
            terms = table.terms(s, mu)
            undone = [w / cal.cap_gain(p[0], p[1]) if kind == "cap" else w for w, kind, p in terms]
            assert all(w >= 0.0 for w in undone) and sum(undone) == pytest.approx(1.0, abs=1e-6)
            assert all(cal.CAP_MIN_SIZE <= p[0] <= 1.0 for _, kind, p in terms if kind == "cap")
    # Cycles' toon intensity, 1 within (1 - ramp) A and falling linearly to 0 at A, over the
    # cap of A = size * 90 degrees, normalised by its solid angle (bsdf_toon.h).
    for size, ramp in ((0.004, 0.5), (0.1, 0.0), (0.3, 0.4), (0.8, 1.0), (1.0, 0.7)):
        outer = size * math.pi / 2
        theta = np.linspace(0.0, outer, 400_001)
        inner = outer * (1.0 - ramp)
        fall = np.clip(1.0 - (theta - inner) / max(outer - inner, 1e-30), 0.0, 1.0)
        intensity = np.where(theta < inner, 1.0, fall)
        albedo = np.trapz(intensity * np.sin(theta), theta) / (1.0 - math.cos(outer))
        assert albedo * cal.cap_gain(size, ramp) == pytest.approx(1.0, rel=1e-6)
    columns = {name: (0.0, 0.0) for name in cal.CAP_COLUMNS}
    with pytest.raises(ValueError, match="sum to 0.0000, not 1"):
        cal.CapTable((0.0, 1.0), columns)
    with pytest.raises(ValueError, match="needs the columns"):
        cal.CapTable((0.0, 1.0), {"MIRROR": (0.0, 1.0)})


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
    glossy = [n for n in tree.nodes
              if n.bl_idname == "ShaderNodeBsdfAnisotropic" and n.distribution == "MULTI_GGX"]  # fmt: skip
    assert len(glossy) == 2
    _, outer = halves(tree)
    inner = outer.inputs[1].links[0].from_node
    assert outer.inputs[2].links[0].from_node.bl_idname == "ShaderNodeBsdfDiffuse"
    assert inner.bl_idname == "ShaderNodeMixShader"
    assert [inner.inputs[i].links[0].from_node for i in (1, 2)] == glossy
    values = TreeValues(tree)
    for s in np.linspace(0.0, 1.0, 41):
        for mu in (0.0, 0.25, 0.7, 1.0):
            value = values.at(s, mu)
            (wd, _, _), (w1, _, r1), (w2, _, r2) = cal.proxy_terms(s, mu)
            assert value(glossy[0].inputs["Roughness"]) == pytest.approx(r1, abs=1e-6)
            assert value(glossy[1].inputs["Roughness"]) == pytest.approx(r2, abs=1e-6)
            assert value(outer.inputs["Fac"]) == pytest.approx(wd, abs=1e-6)
            for lobe, node in enumerate(glossy, start=1):
                k = value(bend_of(node))
                assert k == pytest.approx(cal.TABLE.bend(s, mu, lobe), abs=1e-6)
            share = w2 / (w1 + w2) if w1 + w2 > 0 else None
            if share is not None:
                assert value(inner.inputs["Fac"]) == pytest.approx(share, abs=1e-6)


def test_node_group_cap_half_implements_the_cap_table(fresh, extension):
    from bench.scenes import bpy_scene

    cal = calibration(extension)
    mat = bpy_scene.material("m", "fast_lerp", (0.8, 0.8, 0.8), 0.5)
    tree = bpy_scene.shader_node(mat).node_tree
    caps_half, _ = halves(tree)
    lobes = summed(caps_half)
    kinds = [n.bl_idname for n in lobes]
    assert kinds == ["ShaderNodeBsdfDiffuse", "ShaderNodeBsdfAnisotropic"] + [
        "ShaderNodeBsdfToon"] * cal.CAP_COUNT  # fmt: skip
    diffuse, mirror, caps = lobes[0], lobes[1], lobes[2:]
    assert mirror.distribution == "GGX" and mirror.inputs["Roughness"].default_value == 0.0
    assert all(c.component == "GLOSSY" for c in caps)
    values = TreeValues(tree)
    for s in np.linspace(0.0, 1.0, 41):
        for mu in (0.0, 0.25, 0.7, 1.0):
            value = values.at(s, mu)
            terms = cal.CAP_TABLE.terms(s, mu)
            assert value(colour_weight(diffuse)) == pytest.approx(terms[0][0], abs=1e-6)
            assert value(colour_weight(mirror)) == pytest.approx(terms[1][0], abs=1e-6)
            for node, (weight, _, (size, ramp, bend)) in zip(caps, terms[2:], strict=True):
                assert value(colour_weight(node)) == pytest.approx(weight, rel=1e-5,
                                                                             abs=1e-6)  # fmt: skip
                assert value(node.inputs["Size"]) == pytest.approx(
                    size * (1.0 - ramp), abs=1e-6)  # fmt: skip
                assert value(node.inputs["Smooth"]) == pytest.approx(size * ramp,
                                                                               abs=1e-6)  # fmt: skip
                assert value(bend_of(node)) == pytest.approx(bend, abs=1e-6)


def test_osl_shader_carries_the_same_table(extension):
    cal = calibration(extension)
    with open(os.path.join(ROOT, "osl", "fast_lerp.osl")) as f:
        text = f.read()

    def array(name):
        values = re.search(rf"#define FAST_LERP_{name} \{{([^}}]*)\}}", text).group(1)
        return [float(v) for v in values.split(",")]

    table = cal.CAP_TABLE
    assert int(re.search(r"#define FAST_LERP_KNOTS (\d+)", text).group(1)) == len(table.knots)
    assert int(re.search(r"#define FAST_LERP_CAPS (\d+)", text).group(1)) == cal.CAP_COUNT
    min_size = float(re.search(r"#define FAST_LERP_CAP_MIN_SIZE ([0-9.]+)", text).group(1))
    assert min_size == cal.CAP_MIN_SIZE
    np.testing.assert_allclose(array("SMOOTHNESS"), table.knots, atol=1e-6)
    for name in cal.CAP_COLUMNS:
        np.testing.assert_allclose(array(name), table.columns[name], atol=1e-6)
