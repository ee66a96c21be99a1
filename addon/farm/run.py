"""The farm's client: plan the frames, run their parts on a Dask cluster, merge and write.

With no scheduler address it starts a local cluster of process workers (one
bpy per process, ``nthreads=1``, the cores split between their kernels). A
part that raises or whose worker dies is resubmitted, preferably to another
worker, up to ``retries`` times, then its frame is reported as failed. A
frame is written by the client under a temporary name and renamed when
complete, so a killed run leaves only whole frames and a rerun skips them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import logging
import os
import pickle
import signal
import sys
import time
import uuid
from dataclasses import dataclass, field

from . import frames as plan

# The task module, also the workers' Dask preload: they import it as a top-level module of this
# name, so it must not be imported as part of the add-on's package here either.
PRELOAD = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fast_lerp_farm_worker.py")


def _task_module():
    name = os.path.splitext(os.path.basename(PRELOAD))[0]
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, PRELOAD)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


task = _task_module()
EVENT_TOPIC, Part = task.EVENT_TOPIC, task.Part

CONNECT_TIMEOUT_S = 5
CORES_PER_WORKER = 4  # the default local core group: one bpy process per four cores


class FarmError(RuntimeError):
    """A farm run that cannot go on (a cluster or a file), reported as one line."""


class FarmInputError(FarmError):
    """A bad argument (exit status 2)."""


@dataclass
class FarmOptions:
    blend: str
    frames: str | None  # '1-250', '1,5,9'; None: the scene's frame range
    out: str  # 'renders/####.exr'
    scheduler: str | None = None  # tcp://HOST:8786; None: a local cluster
    workers: int = 0  # local cluster size (0: one per CORES_PER_WORKER cores)
    threads: int = 0  # kernel threads per worker (0: local cores / workers, remote all)
    split: int = 1  # sample ranges per frame
    retries: int = 2
    overwrite: bool = False
    samples: int | None = None
    overrides: dict = field(default_factory=dict)  # max_bounces, mode, seed, resolution
    verbose: bool = False


@dataclass
class Summary:
    frames: int = 0  # asked for
    rendered: int = 0
    skipped: int = 0  # already complete on disk
    failed: dict = field(default_factory=dict)  # frame -> reason
    retries: int = 0
    retried_frames: list = field(default_factory=list)
    tasks: int = 0
    cancelled: bool = False
    seconds: float = 0.0
    startup_seconds: float = 0.0  # from the start to the first task submitted (cluster start)
    frame_seconds: list = field(default_factory=list)  # per rendered frame: its parts' task time
    dashboard: str | None = None
    workers: int = 0

    def lines(self) -> list[str]:
        per = sum(self.frame_seconds) / len(self.frame_seconds) if self.frame_seconds else 0.0
        out = [
            f"frames: {self.rendered} rendered, {self.skipped} already done, "
            f"{len(self.failed)} failed of {self.frames}; {self.tasks} tasks, "
            f"{self.retries} retries; {self.workers} workers",
            f"time: {self.seconds:.1f} s in all, {per:.2f} s of task time per frame",
        ]
        for frame, reason in sorted(self.failed.items()):
            out.append(f"frame {frame} failed: {reason}")
        if self.cancelled:
            out.append("cancelled: only complete frames were written")
        return out


def local_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise FarmError(
            f"the farm needs Dask: {sys.executable} -m pip install 'dask[distributed]' "
            "(see tests/requirements.txt for the tested versions)"
        ) from None
    return distributed


@contextlib.contextmanager
def connect(options: FarmOptions, log):
    """A Dask client of the scheduler, or of a new local cluster, with at least one worker;
    yields (client, kernel threads per worker) and logs the workers and the dashboard."""
    distributed = _import_distributed()
    import dask

    if options.scheduler:
        try:
            client = distributed.Client(options.scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise FarmError(
                f"cannot reach the Dask scheduler at {options.scheduler}: {exc}"
            ) from None
        try:
            _log_workers(client, options, log)
            yield client, options.threads
        finally:
            client.close()
        return
    cores = local_cores()
    workers = options.workers or max(1, cores // CORES_PER_WORKER)
    threads = options.threads or max(1, cores // workers)
    # The scheduler is in this process: a task whose worker dies fails at once and the
    # client resubmits it (counted, reported), instead of the scheduler's silent reruns.
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), _main_not_reimported():
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            silence_logs=logging.ERROR,
            dashboard_address=":8787",
            preload=[PRELOAD],
        )
        client = distributed.Client(cluster)
    try:
        _log_workers(client, options, log)
        yield client, threads
    finally:
        client.close()
        cluster.close()


@contextlib.contextmanager
def _main_not_reimported():
    """Start processes without the client's main module: multiprocessing's spawn imports it in
    every child (a script such as ``python -m bench.calibrate``), where ``import bpy`` finds
    Blender's scripts/modules/bpy on the inherited sys.path instead of the module and fails.
    The workers need only their preload."""
    main = sys.modules["__main__"]
    saved = {
        name: main.__dict__[name] for name in ("__spec__", "__file__") if name in main.__dict__
    }
    main.__spec__ = None
    main.__dict__.pop("__file__", None)
    try:
        yield
    finally:
        main.__dict__.update(saved)


def _blender_scene(options: FarmOptions):
    """Open the .blend on the client: its frame range, samples and colour management."""
    import bpy

    from .. import export
    from .service import apply_overrides

    if not os.path.isfile(options.blend):
        raise FarmError(f"no such .blend file: {options.blend}")
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(options.blend))
    scene = bpy.context.scene
    apply_overrides(scene, options.overrides)
    if options.samples is not None:
        scene.fast_lerp.samples = options.samples
    return scene, export.render_settings(scene).samples, export.frame_range(scene)


def plan_frames(options: FarmOptions, scene_frames: tuple[int, int]) -> list[int]:
    first, last = scene_frames
    if options.frames is None:
        return list(range(first, last + 1))
    try:
        wanted = plan.parse_frames(options.frames)
    except ValueError as exc:
        raise FarmInputError(str(exc)) from None
    outside = [f for f in wanted if not first <= f <= last]
    if outside:
        raise FarmInputError(
            f"--frames {options.frames}: frame {outside[0]} lies outside the scene's "
            f"frames {first}-{last}"
        )
    return wanted


class _Progress:
    def __init__(self, total: int, stream, noun: str = "frames"):
        self.total, self.done, self.stream, self.noun = total, 0, stream, noun
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def step(self, message: str) -> None:
        self.done += 1
        width = 30
        filled = width * self.done // max(self.total, 1)
        bar = f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} {self.noun}"
        if self.tty:
            self.stream.write(f"\r{bar}  {message}\033[K")
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(f"{bar}  {message}\n")
        self.stream.flush()


def render_frames(options: FarmOptions, log=print, on_event=None) -> Summary:
    """Render the frames (FarmError: bad input); ``on_event(dict)`` sees the workers' events."""
    from ..cli import FORMATS
    from .output import blender_pixels, remove_stale_temporaries, write_frame

    started = time.perf_counter()
    try:
        pattern = plan.check_pattern(options.out, FORMATS)
        for name in ("retries", "workers", "threads"):
            if getattr(options, name) < 0:
                raise ValueError(f"--{name} must be at least 0, got {getattr(options, name)}")
    except ValueError as exc:
        raise FarmInputError(str(exc)) from None
    scene, total_samples, scene_frames = _blender_scene(options)
    wanted = plan_frames(options, scene_frames)
    try:
        ranges = plan.sample_ranges(total_samples, options.split)
    except ValueError as exc:
        raise FarmInputError(str(exc)) from None
    summary = Summary(frames=len(wanted))
    blend = os.path.abspath(options.blend)
    remove_stale_temporaries(os.path.dirname(os.path.abspath(plan.frame_path(pattern, 0))))
    todo = []
    for frame in wanted:
        if os.path.exists(plan.frame_path(pattern, frame)) and not options.overwrite:
            summary.skipped += 1
        else:
            todo.append(frame)
    if not todo:
        log(f"fast_lerp farm: all {len(wanted)} frames already done (--overwrite redoes them)")
        summary.seconds = time.perf_counter() - started
        return summary

    distributed = _import_distributed()
    with connect(options, log) as (client, threads):
        summary.workers = len(client.scheduler_info()["workers"])
        summary.dashboard = client.dashboard_link
        _check_scene(client, blend)

        def event(message):
            payload = message[1] if isinstance(message, tuple) else message
            if options.verbose:
                log(f"fast_lerp farm: frame {payload['frame']} part {payload['part'] + 1}: "
                    f"{payload['event']} (pid {payload.get('pid')})")  # fmt: skip
            if on_event is not None:
                on_event(payload)

        client.subscribe_topic(EVENT_TOPIC, event)
        addon_location = _addon_location()
        run_id = uuid.uuid4().hex[:8]
        parts_of: dict[int, list] = {frame: [None] * len(ranges) for frame in todo}
        attempts: dict[tuple[int, int], int] = {}
        task_seconds: dict[int, float] = {frame: 0.0 for frame in todo}

        def submit(frame: int, index: int, avoid: str | None = None):
            first, count = ranges[index]
            part = Part(blend, frame, first, count, total_samples, threads, dict(options.overrides),
                        index, len(ranges), *addon_location)  # fmt: skip
            attempt = attempts.get((frame, index), 0)
            attempts[(frame, index)] = attempt + 1
            summary.tasks += 1
            restrict = {}
            if avoid is not None:
                others = [w for w in client.scheduler_info()["workers"] if w != avoid]
                if others:
                    restrict = {"workers": others, "allow_other_workers": True}
            return client.submit(task.render_part, dataclasses.asdict(part), key=f"fast-lerp-{run_id}-{frame}-{index}-"
                                 f"{attempt}", pure=False, **restrict)  # fmt: skip

        template = dataclasses.asdict(Part(blend, 0, 0, 1, 1, threads, {}, 0, 1, *addon_location))
        try:
            client.run(task.warm_up, template)
        except Exception as exc:  # a worker without bpy or the add-on, say
            raise FarmError(f"the workers' Blender processes did not start: {exc}") from None
        futures = {}
        summary.startup_seconds = time.perf_counter() - started
        for frame in todo:
            for index in range(len(ranges)):
                futures[submit(frame, index)] = (frame, index)
        progress = _Progress(len(todo), sys.stderr)
        pending = distributed.as_completed(list(futures))
        previous_handler = _ctrl_c_raises()
        try:
            for future in pending:
                frame, index = futures.pop(future)
                if frame in summary.failed:
                    continue
                if future.status == "error":
                    exc = future.exception()
                    worker = getattr(getattr(exc, "last_worker", None), "address", None)
                    reason = _reason(exc)
                    if attempts[(frame, index)] <= options.retries and not isinstance(
                        exc, FileNotFoundError
                    ):
                        summary.retries += 1
                        if frame not in summary.retried_frames:
                            summary.retried_frames.append(frame)
                        log(f"fast_lerp farm: frame {frame} part {index + 1}: {reason}; retrying")
                        retry = submit(frame, index, avoid=worker)
                        futures[retry] = (frame, index)
                        pending.add(retry)
                    else:
                        summary.failed[frame] = reason
                        for other, (f, _) in list(futures.items()):
                            if f == frame:
                                other.cancel()
                        progress.step(f"frame {frame} failed")
                    continue
                done = pickle.loads(future.result())
                task_seconds[frame] += done.seconds
                parts_of[frame][index] = done
                if any(p is None for p in parts_of[frame]):
                    continue
                _write(frame, parts_of.pop(frame), scene, pattern, blender_pixels, write_frame)
                summary.rendered += 1
                summary.frame_seconds.append(task_seconds[frame])
                progress.step(f"frame {frame} done")
        except KeyboardInterrupt:
            summary.cancelled = True
            client.cancel(list(futures))
        finally:
            if previous_handler is not None:
                signal.signal(signal.SIGINT, previous_handler)
            with contextlib.suppress(Exception):
                client.unsubscribe_topic(EVENT_TOPIC)
    summary.seconds = time.perf_counter() - started
    return summary


def scene_files(paths: list[str]) -> list[str]:
    """The .blend files named, a folder standing for the .blend files in it (sorted)."""
    found = []
    for path in paths:
        if os.path.isdir(path):
            found += sorted(os.path.join(path, n) for n in os.listdir(path) if n.endswith(".blend"))
        elif os.path.isfile(path):
            found.append(path)
        else:
            raise FarmInputError(f"no such .blend file or folder: {path}")
    if not found:
        raise FarmInputError(f"no .blend files in {', '.join(paths)}")
    return [os.path.abspath(p) for p in found]


def run_commands(options: FarmOptions, jobs: list[tuple[str, list[str]]], log=print,
                 scenes=()) -> list:  # fmt: skip
    """Run one ``fast_lerp`` command per (label, argv) on the cluster (run_jobs): the
    service.CommandResults in order, a job that failed every try as its reason (a str)."""
    return run_jobs(options, [(label, {"argv": argv}) for label, argv in jobs], log, scenes,
                    noun="scenes")  # fmt: skip


def run_calls(options: FarmOptions, calls: list[tuple[str, str, str, tuple]], log=print,
              cluster=None) -> list:  # fmt: skip
    """Call one function per (label, module, function, args) in the workers' Blender processes
    (run_jobs), as ``function(*args, threads=...)`` with the worker's kernel threads: the
    return values in order, a call that failed every try as its reason (a str)."""
    jobs = [(label, {"call": (module, function), "args": tuple(args)})
            for label, module, function, args in calls]  # fmt: skip
    return run_jobs(options, jobs, log, cluster=cluster)


def run_jobs(options: FarmOptions, jobs: list[tuple[str, dict]], log=print, scenes=(),
             noun: str = "tasks", cluster=None) -> list:  # fmt: skip
    """Run each (label, job) in a worker's Blender process (service.serve: ``argv``, a command,
    or ``call``, a function), retried as render parts are, after checking that every worker
    sees the ``scenes``; the unpickled results in order, a job that failed every try as its
    reason (a str). ``cluster``: the (client, threads) of an open ``connect``, else one is
    opened for these jobs."""
    distributed = _import_distributed()
    results: list = [None] * len(jobs)
    location = _addon_location()
    with contextlib.nullcontext(cluster) if cluster else connect(options, log) as (client, threads):
        for scene in scenes:
            _check_scene(client, scene)
        run_id = uuid.uuid4().hex[:8]
        attempts = [0] * len(jobs)

        def submit(i: int):
            attempts[i] += 1
            job = {**jobs[i][1], "label": jobs[i][0], "threads": threads, "package": location[0],
                   "root": location[1], "blender": location[2]}  # fmt: skip
            return client.submit(task.run_job, job, key=f"fast-lerp-{run_id}-{i}-"
                                 f"{attempts[i]}", pure=False)  # fmt: skip

        futures = {submit(i): i for i in range(len(jobs))}
        pending = distributed.as_completed(list(futures))
        progress = _Progress(len(jobs), sys.stderr, noun)
        previous_handler = _ctrl_c_raises()
        try:
            for future in pending:
                i = futures.pop(future)
                if future.status == "error":
                    reason = _reason(future.exception())
                    if attempts[i] <= options.retries:
                        log(f"fast_lerp farm: {jobs[i][0]}: {reason}; retrying")
                        retry = submit(i)
                        futures[retry] = i
                        pending.add(retry)
                        continue
                    results[i] = reason
                else:
                    results[i] = pickle.loads(future.result())
                progress.step(jobs[i][0])
        except KeyboardInterrupt:
            client.cancel(list(futures))
            raise
        finally:
            if previous_handler is not None:
                signal.signal(signal.SIGINT, previous_handler)
    return results


def _check_scene(client, blend: str) -> None:
    """FarmError unless every worker sees the .blend at ``blend``."""
    missing = [w for w, ok in client.run(task.scene_present, blend).items() if not ok]
    if missing:
        raise FarmError(
            f"scene {blend} is missing on worker {missing[0]}: put it on storage every "
            "worker sees at the same path"
        )


def _log_workers(client, options: FarmOptions, log) -> None:
    log(f"fast_lerp farm: {_worker_count(client, options)} workers, "
        f"dashboard {client.dashboard_link}")  # fmt: skip


def _worker_count(client, options: FarmOptions) -> int:
    """The cluster's workers; FarmError if there is none after CONNECT_TIMEOUT_S (the tasks
    would wait for ever)."""
    try:
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
    except (TimeoutError, OSError):
        raise FarmError(
            f"the Dask scheduler at {options.scheduler or 'this machine'} has no workers: start "
            "them with `dask worker` (README, Render farm)"
        ) from None
    return len(client.scheduler_info()["workers"])


def _ctrl_c_raises():
    """Make Ctrl+C raise KeyboardInterrupt (bpy installs a handler of its own); the handler
    it replaced, for signal.signal to restore (None off the main thread: left alone)."""
    try:
        return signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:
        return None


def _addon_location() -> tuple[str, str, str]:
    """(package, folder to import it from, Blender binary) for the workers' Blender processes:
    this add-on as the client imported it, run by the client's kind of Blender."""
    import bpy

    package = __package__.rsplit(".", 1)[0]
    top = sys.modules[package.split(".")[0]]
    root = "" if package.startswith("bl_ext.") else os.path.dirname(os.path.dirname(top.__file__))
    return package, root, bpy.app.binary_path  # '' for bpy as a Python module


def _write(frame, parts, scene, pattern, blender_pixels, write_frame) -> None:
    from fastlerp_kernel import merge_results

    merged = merge_results([p.result for p in parts])
    pixels = blender_pixels(merged, parts[0].display, parts[0].transparent)
    write_frame(scene, pixels, plan.frame_path(pattern, frame))


def _reason(exc: BaseException) -> str:
    name = type(exc).__name__
    if name == "KilledWorker":
        return "its worker died"
    text = str(exc).strip().splitlines()
    return f"{name}: {text[-1] if text else ''}"
