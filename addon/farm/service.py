"""The Blender process behind a farm worker: renders parts on its main thread.

bpy runs only on the thread that imported it, and a Dask worker runs its tasks
on other threads, so each worker starts one of these processes (worker.py)
and hands it the parts one at a time over a socket. This process opens the
.blend afresh for every part, sets the frame, exports the evaluated scene
(export/ reads the bpy data) and renders the range with
``fastlerp_kernel.render(first_sample=...)``. It also runs a study's jobs: a
``fast_lerp`` command (farm check, farm compare) or a function call (the renders of
bench/calibrate.py). It exits when its worker does.
"""

from __future__ import annotations

import importlib
import io
import os
import pickle
import sys
import threading
import time
import traceback
from dataclasses import dataclass


@dataclass
class PartResult:
    result: object  # fastlerp_kernel.RenderResult of the range
    display: object  # a kernel Scene with the film and world only (session.displayed_combined)
    transparent: bool
    pid: int
    seconds: float  # open, export and render


@dataclass
class CommandResult:
    """A ``fast_lerp`` command run in a worker's Blender process: its exit status and output."""

    status: int
    stdout: str
    stderr: str


def apply_overrides(scene, overrides: dict) -> None:
    """The command line's settings over the file's: max_bounces, mode, seed, resolution."""
    props = scene.fast_lerp
    for name in ("max_bounces", "seed"):
        if overrides.get(name) is not None:
            setattr(props, name, overrides[name])
    if overrides.get("mode") is not None:
        props.mode = overrides["mode"].upper()
    if overrides.get("resolution") is not None:
        scene.render.resolution_x, scene.render.resolution_y = overrides["resolution"]
        scene.render.resolution_percentage = 100


def _addon():
    """The add-on package, its properties registered in this process (once)."""
    import bpy

    package = importlib.import_module(__package__.rsplit(".", 1)[0])
    if not hasattr(bpy.types.Scene, "fast_lerp"):  # an enabled extension may have done it
        package.register()
    return package


def render_in_blender(part: dict) -> PartResult:
    """Render samples [first_sample, first_sample + samples) of one frame of the .blend."""
    import bpy
    import fastlerp_kernel
    from fastlerp_kernel.scene import Scene

    start = time.perf_counter()
    export = importlib.import_module(_addon().__name__ + ".export")
    bpy.ops.wm.open_mainfile(filepath=part["blend"])
    scene = bpy.context.scene
    apply_overrides(scene, part["overrides"])
    scene.frame_set(part["frame"])
    exported = export.export_scene(bpy.context.evaluated_depsgraph_get())
    options = exported.settings.kernel_options()
    options["threads"] = part["threads"]
    result = fastlerp_kernel.render(
        exported.scene,
        samples=part["samples"],
        first_sample=part["first_sample"],
        total_samples=part["total_samples"],
        **options,
    )
    result.warnings = list(dict.fromkeys(exported.warnings + result.warnings))
    display = Scene()
    display.film, display.world = exported.scene.film, exported.scene.world
    return PartResult(result, display, exported.settings.transparent, os.getpid(),
                      time.perf_counter() - start)  # fmt: skip


def run_command(job: dict) -> CommandResult:
    """Run ``fast_lerp`` with ``job['argv']`` (check, compare: one scene) as the command line does."""
    from contextlib import redirect_stderr, redirect_stdout

    cli = importlib.import_module(_addon().__name__ + ".cli")
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        status = cli.run(list(job["argv"]))
    return CommandResult(status, out.getvalue(), err.getvalue())


def run_call(job: dict):
    """Call ``job['call']`` = (module, function) with ``job['args']`` and the worker's kernel
    ``threads`` in this process (a study's renders: bench/calibrate.py); its return value."""
    module, function = job["call"]
    return getattr(importlib.import_module(module), function)(*job["args"], threads=job["threads"])


def _exit_with_parent() -> None:
    parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(0.25)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def serve(fd: int) -> None:
    """Say ('ready', pid), then answer parts from the socket ``fd`` until it closes:
    ('ok', PartResult, CommandResult or a call's value, as bytes) or ('error', exception type
    name, message)."""
    from multiprocessing.connection import Connection

    _exit_with_parent()
    connection = Connection(fd)
    _addon()
    connection.send_bytes(pickle.dumps(("ready", os.getpid())))
    while True:
        try:
            part = pickle.loads(connection.recv_bytes())
        except EOFError:
            return
        try:
            if "argv" in part:
                work = run_command
            elif "call" in part:
                work = run_call
            else:
                work = render_in_blender
            reply = ("ok", pickle.dumps(work(part)))
        except Exception as exc:  # reported to the worker, which raises it to the client
            traceback.print_exc(file=sys.stderr)
            reply = ("error", type(exc).__name__, str(exc))
        connection.send_bytes(pickle.dumps(reply))
