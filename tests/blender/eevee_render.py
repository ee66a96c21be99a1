"""Run by test_eevee.py in its own process (so a hung EEVEE can be killed): the standard
scene's sphere at s = 0 (chalk, the floor hidden) rendered by EEVEE and by Cycles through
the Fast Lerp node's proxy; prints a JSON verdict with their relative error on the sphere,
and the mean of the sphere emitting the node tree's engine switch (nodes._is_eevee) in
each engine.

The floor is hidden so that no bounce light enters: EEVEE traces it in screen space
(bench/proxy_accuracy.py's EEVEE column measures the whole scene), and this checks that
EEVEE renders the node's proxy itself.
"""

import json
import os
import sys

import bpy
import numpy as np

import addon
from addon import nodes
from addon.compare import cycles, eevee, kernel, metrics
from bench.scenes import standard_scene

SIZE = 32
CYCLES_SAMPLES = 256
EEVEE_SAMPLES = 16
BOUNCES = 4

addon.register()
verdict = {"ok": False}
try:
    scene = standard_scene.build("chalk", size=SIZE, bounces=BOUNCES)
    bpy.data.objects["Floor"].hide_render = True
    exported = kernel.exported_scene(bpy.context.evaluated_depsgraph_get()).scene
    names = [m["name"] for m in exported.materials]
    sphere = kernel.coverage(exported)[..., names.index("chalk")]
    with cycles.unbiased_settings(scene, BOUNCES):
        a, _ = cycles.render(scene, CYCLES_SAMPLES, 21)
        b, _ = cycles.render(scene, CYCLES_SAMPLES, 22)
    a, b = a[..., :3].astype(np.float64), b[..., :3].astype(np.float64)
    reference = 0.5 * (a + b)
    with eevee.reference_settings(scene):
        image, seconds = eevee.render(scene, EEVEE_SAMPLES)
    image = image[..., :3].astype(np.float64)
    weight = sphere[..., None]
    # The sphere emitting the switch: 1 in EEVEE, 0 in Cycles.
    switch = bpy.data.materials.new("switch")
    switch.use_nodes = True
    tree = switch.node_tree
    emission = tree.nodes.new("ShaderNodeEmission")
    tree.links.new(nodes._is_eevee(tree.nodes, tree.links), emission.inputs["Strength"])
    tree.links.new(emission.outputs["Emission"], tree.nodes["Material Output"].inputs["Surface"])
    bpy.data.objects["Sphere"].data.materials[0] = switch
    with cycles.unbiased_settings(scene, BOUNCES):
        switch_cycles, _ = cycles.render(scene, 4, 21)
    with eevee.reference_settings(scene):
        switch_eevee, _ = eevee.render(scene, 1)
    verdict = {
        "ok": True,
        "error": metrics.relative_error(image, reference, sphere),
        "bias": float(np.sum(weight * (image - reference)) / np.sum(weight * reference)),
        # E|a - b| / 2 = sqrt(2/pi) sigma of the mean of the two Cycles renders.
        "cycles_noise": float(np.sum(weight * np.abs(a - b)) / 2 / np.sum(weight * reference)),
        "eevee_seconds": seconds,
        # Pixels the sphere covers whole (its rim blends with the world).
        "switch_cycles": float(np.max(switch_cycles[sphere > 0.999, :3])),
        "switch_eevee": float(np.min(switch_eevee[sphere > 0.999, :3])),
    }
except Exception as exc:
    verdict = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
print("VERDICT " + json.dumps(verdict))
sys.stdout.flush()
os._exit(0)
