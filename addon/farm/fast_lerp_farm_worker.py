"""The farm's task on a Dask worker: hand one part to this worker's Blender process.

A worker is a thin Dask process (``nthreads=1``: one task at a time) that owns
one headless Blender process (service.py), started on its first task and
reused; bpy must run on that process's main thread. This file is also the
workers' Dask preload (``dask worker --preload .../addon/farm/fast_lerp_farm_worker.py``):
they import it as the top-level module ``fast_lerp_farm_worker``, under which the
client submits its functions, so a worker needs Dask and this file only, not the
add-on's package (which imports bpy) nor the client's name for it (``addon``, or
``bl_ext.*`` in Blender). The Blender process imports the add-on by the package
name and folder the client gives. A render that fails raises here (the client retries it on
another worker); a Blender process that dies is restarted for the next part.
"""

from __future__ import annotations

import os
import pickle
import socket
import subprocess
import sys
import threading
from dataclasses import dataclass, field

EVENT_TOPIC = "fast-lerp-farm"

# The Blender process: bpy first (an enabled extension registers its package), then the
# add-on's service by name. The add-on's folder goes on sys.path here, not through
# PYTHONPATH: a Blender binary's Python ignores the environment unless started with
# --python-use-system-env, and this must work in both Blender and the bpy module.
_SERVICE = (
    "import sys, importlib\n"
    "import bpy\n"
    "package, root, fd = sys.argv[-3:]\n"
    "if root and root not in sys.path: sys.path.insert(0, root)\n"
    "importlib.import_module(package + '.farm.service').serve(int(fd))\n"
)


@dataclass(frozen=True)
class Part:
    """One task: samples [first_sample, first_sample + samples) of ``frame``."""

    blend: str
    frame: int
    first_sample: int
    samples: int
    total_samples: int
    threads: int = 0
    overrides: dict = field(default_factory=dict)  # max_bounces, mode, seed, resolution
    index: int = 0  # which part of the frame
    parts: int = 1
    package: str = "addon"  # the add-on package the Blender process imports
    root: str = ""  # the folder to import it from ('' if Blender finds it: an extension)
    blender: str = ""  # a Blender binary to run it in (else this Python with the bpy module)


class SceneMissing(FileNotFoundError):
    """The .blend is not on this worker's file system."""


class RenderFailed(RuntimeError):
    """The Blender process raised, or died, rendering a part."""


class _Service:
    def __init__(self, part: dict):
        ours, theirs = socket.socketpair()
        args = [part["package"], part["root"], str(theirs.fileno())]
        if part["blender"]:
            command = [part["blender"], "-b", "--python-expr", _SERVICE, "--", *args]
        else:
            command = [sys.executable, "-c", _SERVICE, *args]
        self.process = subprocess.Popen(command, pass_fds=(theirs.fileno(),),
                                        stdout=subprocess.DEVNULL)  # fmt: skip
        theirs.close()
        from multiprocessing.connection import Connection

        self.connection = Connection(ours.detach())
        self.ready = False

    def wait_ready(self) -> None:
        """Wait for the process to have imported bpy and the add-on."""
        if self.ready:
            return
        try:
            pickle.loads(self.connection.recv_bytes())
        except (EOFError, OSError):
            code = self.process.wait()
            raise RenderFailed(f"the Blender process did not start (exit status {code})") from None
        self.ready = True

    def call(self, part: dict) -> bytes:
        self.wait_ready()
        try:
            self.connection.send_bytes(pickle.dumps(part))
            reply = pickle.loads(self.connection.recv_bytes())
        except (EOFError, OSError):
            code = self.process.wait()
            raise RenderFailed(f"the Blender process died (exit status {code})") from None
        if reply[0] == "ok":
            return reply[1]
        raise RenderFailed(f"{reply[1]}: {reply[2]}")

    def close(self) -> None:
        self.connection.close()
        self.process.wait(timeout=10)


_service: _Service | None = None
_lock = threading.Lock()


def _log(event: str, part: dict, **extra) -> None:
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):
        return
    worker.log_event(EVENT_TOPIC, {"event": event, "frame": part["frame"], "part": part["index"],
                                   "pid": os.getpid(), **extra})  # fmt: skip


def scene_present(path: str) -> bool:
    """Whether this worker sees the .blend (the client asks every worker before submitting)."""
    return os.path.isfile(path)


def start_blender(part: dict) -> _Service:
    """This worker's Blender process, started if it is not running."""
    global _service
    with _lock:
        if _service is None or _service.process.poll() is not None:
            _service = _Service(part)
        return _service


async def warm_up(part: dict) -> int:
    """Start this worker's Blender process and wait until it is ready (the client runs this on
    every worker before the first task); its pid."""
    import asyncio

    service = start_blender(part)
    await asyncio.get_running_loop().run_in_executor(None, service.wait_ready)
    return service.process.pid


def run_job(job: dict) -> bytes:
    """Run one study job in this worker's Blender process (job: label, package, root, blender,
    and argv, a ``fast_lerp`` command, or call, a function): a pickled service.CommandResult or
    the call's pickled value."""
    global _service
    _log("start", {"frame": job["label"], "index": 0})
    service = start_blender(job)
    with _lock:
        try:
            reply = service.call(job)
        except RenderFailed:
            if service.process.poll() is not None:
                _service = None
            raise
    _log("done", {"frame": job["label"], "index": 0})
    return reply


def render_part(part: dict) -> bytes:
    """Render one part (a Part as a dict) in this worker's Blender process: a pickled
    service.PartResult."""
    global _service
    _log("start", part)
    if not scene_present(part["blend"]):
        raise SceneMissing(f"scene {part['blend']} is missing on this worker")
    start_blender(part)
    with _lock:
        try:
            reply = _service.call(part)
        except RenderFailed:
            if _service.process.poll() is not None:
                _service = None
            raise
    _log("done", part)
    return reply
