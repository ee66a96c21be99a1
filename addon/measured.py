"""Measured BRDFs in Blender: the "Measured BRDF" node and the "Fit to Measured BRDF" operator.

The Measured BRDF node holds a MERL file's path. FAST_LERP renders the table itself (the
kernel's ``measured`` material, with its table sampling; export/material.py). Cycles and
EEVEE cannot read a MERL file: the node's inner tree is its fitted Fast Lerp proxy, a Fast
Lerp node group (nodes.proxy_tree, calibration.py) at the colour and smoothness fitted to the
file, and a neutral grey diffuse (colour 0.8, s = 0) until "Fit Proxy" has run.

The operator fits Fast Lerp's colour and smoothness to a MERL file
(fastlerp_kernel.fit.fit_measured: BRDF space, then rendered images; a minute on two cores,
seconds with "Refine on Images" off): on a Fast Lerp node it asks for the file and sets the
node's Color and Smoothness; on a Measured BRDF node it fits the node's own file and sets its
proxy. The relative error the fit leaves is reported, and kept on the Measured BRDF node.
"""

import os

import bpy
from bpy.props import BoolProperty, FloatProperty, FloatVectorProperty, StringProperty

from . import nodes

NODE_IDNAME = "ShaderNodeFastLerpMeasured"
UNFITTED = ((0.8, 0.8, 0.8), 0.0)  # the proxy before a fit: grey diffuse


def _build_inner_tree(name: str) -> bpy.types.ShaderNodeTree:
    """Normal in, BSDF out: a Fast Lerp proxy group at the node's fitted colour and s."""
    tree = bpy.data.node_groups.new(name, "ShaderNodeTree")
    normal = tree.interface.new_socket("Normal", in_out="INPUT", socket_type="NodeSocketVector")
    normal.hide_value = True
    tree.interface.new_socket("BSDF", in_out="OUTPUT", socket_type="NodeSocketShader")
    group_in = tree.nodes.new("NodeGroupInput")
    proxy = tree.nodes.new("ShaderNodeGroup")
    proxy.name = "Fast Lerp Proxy"
    proxy.node_tree = nodes.proxy_tree()
    group_out = tree.nodes.new("NodeGroupOutput")
    tree.links.new(group_in.outputs["Normal"], proxy.inputs["Normal"])
    tree.links.new(proxy.outputs["BSDF"], group_out.inputs["BSDF"])
    group_in.location, proxy.location, group_out.location = (-240, 0), (0, 0), (240, 0)
    return tree


def set_proxy(node, color, smoothness: float) -> None:
    """Set the Cycles/EEVEE proxy of a Measured BRDF node to Fast Lerp (color, smoothness)."""
    proxy = node.node_tree.nodes["Fast Lerp Proxy"]
    proxy.inputs["Color"].default_value = (*color, 1.0)
    proxy.inputs["Smoothness"].default_value = smoothness


def _changed(node, context) -> None:
    """A property of the node changed: re-evaluate its tree (the viewport re-exports)."""
    node.id_data.update_tag()


class ShaderNodeFastLerpMeasured(bpy.types.ShaderNodeCustomGroup):
    """Measured BRDF (a MERL .binary file): rendered from its table by Fast Lerp; Cycles and
    EEVEE render its fitted Fast Lerp proxy"""

    bl_idname = NODE_IDNAME
    bl_label = "Measured BRDF"
    bl_width_default = 220

    filepath: StringProperty(
        name="File",
        description="The measured BRDF, a MERL .binary file",
        subtype="FILE_PATH",
        update=_changed,
    )
    fit_color: FloatVectorProperty(
        name="Fitted Color", size=3, subtype="COLOR", min=0.0, max=1.0, default=UNFITTED[0]
    )
    fit_smoothness: FloatProperty(name="Fitted Smoothness", min=0.0, max=1.0, default=0.0)
    fit_residual: FloatProperty(name="Fit Error", default=-1.0)  # < 0: not fitted
    fit_source: StringProperty(name="Fitted File")

    @classmethod
    def poll(cls, ntree):
        return ntree.bl_idname == "ShaderNodeTree"

    def init(self, context):
        self.node_tree = _build_inner_tree(".Measured BRDF Proxy")
        set_proxy(self, self.fit_color, self.fit_smoothness)

    def copy(self, node):
        self.node_tree = node.node_tree.copy()

    def draw_buttons(self, context, layout):
        layout.prop(self, "filepath", text="")
        layout.operator(FAST_LERP_OT_fit_measured.bl_idname, text="Fit Proxy", icon="FILE_REFRESH")
        if self.fit_residual < 0.0:
            layout.label(text="Cycles/EEVEE proxy: not fitted (grey diffuse)")
        else:
            stale = self.fit_source != self.filepath
            layout.label(
                text=f"Proxy: s {self.fit_smoothness:.3f}, error {self.fit_residual:.1%}"
                + (" (another file)" if stale else "")
            )


def _target_node(context):
    """The Fast Lerp or Measured BRDF node the operator works on: the node whose button was
    pressed, else the active node of the active object's active material."""
    node = getattr(context, "node", None)
    if node is None:
        obj = context.active_object
        mat = obj.active_material if obj is not None else None
        if mat is not None and mat.node_tree is not None:
            node = mat.node_tree.nodes.active
    if node is None or node.bl_idname not in (nodes.NODE_IDNAME, NODE_IDNAME):
        return None
    return node


class FAST_LERP_OT_fit_measured(bpy.types.Operator):
    """Fit Fast Lerp's Color and Smoothness to a measured BRDF (a MERL .binary file), minimising
    the paper's relative error on rendered images"""

    bl_idname = "fast_lerp.fit_measured"
    bl_label = "Fit to Measured BRDF"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="File", subtype="FILE_PATH", options={"SKIP_SAVE"})
    filter_glob: StringProperty(default="*.binary", options={"HIDDEN"})
    refine_on_images: BoolProperty(
        name="Refine on Images",
        description="Refine the BRDF-space fit on rendered images (about a minute; off: seconds)",
        default=True,
    )

    @classmethod
    def poll(cls, context):
        return _target_node(context) is not None

    def invoke(self, context, event):
        node = _target_node(context)
        if node.bl_idname == NODE_IDNAME:  # fits the node's own file
            return self.execute(context)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        from fastlerp_kernel import fit, merl

        node = _target_node(context)
        if node is None:
            self.report({"ERROR"}, "Fast Lerp: no Fast Lerp or Measured BRDF node to fit")
            return {"CANCELLED"}
        chosen = node.filepath if node.bl_idname == NODE_IDNAME else self.filepath
        if not chosen:
            self.report({"ERROR"}, "Fast Lerp: choose a MERL .binary file first")
            return {"CANCELLED"}
        path = bpy.path.abspath(chosen)
        wm = context.window_manager
        steps = []

        def progress(message):  # one line per step of the fit (about 40 with images)
            steps.append(message)
            wm.progress_update(min(len(steps), 40))

        wm.progress_begin(0, 40)
        try:
            brdf = merl.read(path)
            result = fit.fit_measured(brdf, images=self.refine_on_images, log=progress)
        except (ValueError, RuntimeError, OSError) as exc:
            self.report({"ERROR"}, f"Fast Lerp: {exc}")
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        if node.bl_idname == NODE_IDNAME:
            node.fit_color, node.fit_smoothness = result.color, result.smoothness
            node.fit_residual, node.fit_source = result.residual, node.filepath
            set_proxy(node, result.color, result.smoothness)
        else:
            node.inputs["Color"].default_value = (*result.color, 1.0)
            node.inputs["Smoothness"].default_value = result.smoothness
        where = "on rendered images" if result.stage == "images" else "in BRDF space"
        r, g, b = result.color
        self.report(
            {"INFO"},
            f"Fast Lerp: {os.path.basename(path)}: colour ({r:.3f}, {g:.3f}, {b:.3f}), "
            f"smoothness {result.smoothness:.4f}, relative error {result.residual:.1%} {where}",
        )
        return {"FINISHED"}


def draw_add_menu(self, context):
    op = self.layout.operator("node.add_node", text="Measured BRDF")
    op.type = NODE_IDNAME
    op.use_transform = True


classes = (ShaderNodeFastLerpMeasured, FAST_LERP_OT_fit_measured)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    for name in nodes.ADD_MENUS:
        menu = getattr(bpy.types, name, None)
        if menu is not None:
            menu.append(draw_add_menu)


def unregister():
    for name in nodes.ADD_MENUS:
        menu = getattr(bpy.types, name, None)
        if menu is not None:
            menu.remove(draw_add_menu)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
