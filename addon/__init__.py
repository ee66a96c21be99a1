"""Fast Lerp: a Blender render engine around the fastlerp_kernel path tracer."""

from . import cli, engine, measured, nodes, operators, properties, regression, ui

_modules = (properties, nodes, measured, engine, operators, ui, cli, regression)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
