"""The calibrated proxy (Cycles' caps) against the single-lobe proxy and the bent GGX proxy
(EEVEE's half of the node, Cycles' before the caps), on a scene the fit never saw:
four spheres (s = 0.15 to 0.9) under a small point light (radius 0.25 m) beside a rectangle
light (bench/proxy_accuracy.py's unseen scene, smaller). One comparison of two noisy
images against one FAST_LERP image, at a margin of several noise floors in the bench."""

import importlib

import bpy
import numpy as np
import stats

from bench import proxy_accuracy, single_lobe


def lerp_masks(kernel, exported):
    coverage = kernel.coverage(exported)
    names = [m["name"] for m in exported.materials]
    return {s: coverage[..., names.index(f"s = {s:g}")] for s in proxy_accuracy.UNSEEN_SMOOTHNESS}


def test_cap_proxy_beats_the_single_lobe_and_the_bent_ggx_proxy_on_an_unseen_small_light_scene(
    fresh, extension
):
    cycles = importlib.import_module(f"{extension.__name__}.addon.compare.cycles")
    calibration = importlib.import_module(f"{extension.__name__}.addon.calibration")
    nodes = importlib.import_module(f"{extension.__name__}.addon.nodes")
    kernel = importlib.import_module(f"{extension.__name__}.addon.compare.kernel")
    # 32 pixels: at 16 the lobe-space table's sharp second lobe makes Cycles' highlight
    # pixels so noisy that the error swung 22.9-27.9% between two seeds (noise floor 8.2%).
    scene = proxy_accuracy.unseen_scene(32)
    exported = kernel.exported_scene(bpy.context.evaluated_depsgraph_get()).scene
    masks = lerp_masks(kernel, exported)
    fast_lerp, _, _ = kernel.render(exported, 1024, 3, proxy_accuracy.BOUNCES, "nee")

    def cycles_image():
        with cycles.unbiased_settings(scene, proxy_accuracy.BOUNCES):
            image, _ = cycles.render(scene, 512, 5)
        return image[..., :3].astype(np.float64)

    calibrated = cycles_image()
    lerp_nodes = [n for mat in bpy.data.materials if mat.name.startswith("s = ")
                  for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeFastLerp"]  # fmt: skip
    shipped = [n.node_tree for n in lerp_nodes]
    for n in lerp_nodes:
        n.node_tree = nodes.proxy_tree_of(calibration.TABLE, "GGX alone", cap_table=None)
    bent_ggx = cycles_image()
    for n, tree in zip(lerp_nodes, shipped, strict=True):
        n.node_tree = tree
    for mat in bpy.data.materials:
        if mat.name.startswith("s = "):
            single_lobe.use_in_material(mat)
    single = cycles_image()
    # The mid-range spheres, where the single lobe missed most (the 30% at s = 0.35-0.6).
    # Measured here (seeds 3 and 5): caps 6.6%, bent GGX 12.9%, single lobe 28.9%;
    # bench/proxy_accuracy.py at 96 pixels: 6.7% / 13.9% / 33.5% (s = 0.35) and 8.2% / 19.9% /
    # 36.1% (s = 0.6), noise floors 2.9% and 5.4%.
    weight = masks[0.35] + masks[0.6]
    error_calibrated = stats.relative_error(fast_lerp, calibrated, weight)
    error_single = stats.relative_error(fast_lerp, single, weight)
    error_ggx = stats.relative_error(fast_lerp, bent_ggx, weight)
    assert error_calibrated < error_single, (error_calibrated, error_single)
    assert error_calibrated < error_ggx, (error_calibrated, error_ggx)
