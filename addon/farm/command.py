"""``fast_lerp farm render SCENE.blend --frames 1-250 --out renders/####.exr [...]``."""

from __future__ import annotations

import sys


def add_parser(commands, resolution, setting, integer) -> None:
    """The farm subcommand on the command line's subparsers, with the command line's checked
    argument types: ``resolution`` (WxH), ``setting(name)`` (a render setting's range as the
    UI allows it) and ``integer(lo, hi)``."""
    farm = commands.add_parser("farm", help="render frames on a Dask cluster (local by default)")
    actions = farm.add_subparsers(dest="farm_command", required=True)
    render = actions.add_parser("render", help="render an animation's frames")
    render.add_argument("blend", help="the .blend file (at the same path on every worker)")
    render.add_argument("--frames", help="frames: 1-250, 1,5,9 or 1-250x10 (default: the scene's)")
    render.add_argument("--out", required=True,
                        help="output pattern, '#' for the frame number: renders/####.exr")  # fmt: skip
    render.add_argument("--scheduler", help="a running Dask scheduler, tcp://HOST:8786 "
                        "(default: a local cluster)")  # fmt: skip
    render.add_argument("--workers", type=integer(0, 4096), default=0,
                        help="local cluster: worker processes (default: one per 4 cores)")  # fmt: skip
    render.add_argument("--threads", type=setting("threads"), default=0,
                        help="kernel threads per worker (default: its share of the cores)")  # fmt: skip
    render.add_argument("--split", type=integer(1, 4096), default=1,
                        help="render each frame as N sample ranges on N workers, then merge")  # fmt: skip
    render.add_argument("--retries", type=integer(0, 100), default=2,
                        help="resubmissions of a failed task before its frame fails")  # fmt: skip
    render.add_argument("--overwrite", action="store_true", help="re-render frames already done")
    render.add_argument("--samples", type=setting("samples"), help="samples per pixel")
    render.add_argument(
        "--max-bounces", type=setting("max_bounces"), help="largest number of bounces"
    )
    render.add_argument("--mode", choices=("paper", "nee"), help="light transport mode")
    render.add_argument("--seed", type=setting("seed"), help="random seed")
    render.add_argument("--resolution", type=resolution, help="WIDTHxHEIGHT at 100%%")
    render.add_argument("--verbose", action="store_true", help="log every task's start and end")
    add_studies(actions)


def _add_study(actions, name: str, help_text: str, folder_option: str, folder_help: str):
    study = actions.add_parser(name, help=help_text)
    study.add_argument("scenes", nargs="+", help=".blend files, or folders of them")
    study.add_argument(folder_option, required=True, help=folder_help)
    study.add_argument("--scheduler", help="a running Dask scheduler (default: a local cluster)")
    study.add_argument("--workers", type=int, default=0, help="local cluster: worker processes")
    study.add_argument("--retries", type=int, default=2, help="resubmissions of a failed scene")
    study.add_argument("--args", default="", help=f"options of `fast_lerp {name}` for every "
                       "scene: --args='--samples 16'")  # fmt: skip


def add_studies(actions) -> None:
    """``farm check`` and ``farm compare``: the one-scene commands over many scenes."""
    _add_study(actions, "check", "regression checks of many scenes", "--references",
               "folder of the references, SCENE.exr for SCENE.blend")  # fmt: skip
    _add_study(actions, "compare", "comparisons with Cycles of many scenes", "--out",
               "folder of the reports, one folder per scene")  # fmt: skip


def study(args) -> int:
    """Run ``fast_lerp check`` or ``compare`` for every scene on the cluster; print each scene's
    output, in the scenes' order, as the one-machine commands print it."""
    import os
    import shlex

    from .run import FarmError, FarmInputError, FarmOptions, run_commands, scene_files

    try:
        scenes = scene_files(args.scenes)
        extra = shlex.split(args.args)
    except (FarmError, ValueError) as exc:
        print(f"fast_lerp farm: {exc}", file=sys.stderr)
        return 2
    jobs = []
    for blend in scenes:
        stem = os.path.splitext(os.path.basename(blend))[0]
        if args.farm_command == "check":
            argv = ["check", blend, "--reference", os.path.join(args.references, stem + ".exr")]
        else:
            argv = ["compare", blend, "--out", os.path.join(args.out, stem)]
        jobs.append((os.path.basename(blend), argv + extra))
    options = FarmOptions(blend="", frames=None, out="", scheduler=args.scheduler,
                          workers=args.workers, retries=args.retries)  # fmt: skip
    try:
        results = run_commands(options, jobs, lambda text: print(text, flush=True), scenes)
    except FarmError as exc:
        print(f"fast_lerp farm: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, FarmInputError) else 1
    status = 0
    for (label, _), result in zip(jobs, results, strict=False):
        if isinstance(result, str):
            print(f"fast_lerp farm: {label} failed: {result}", file=sys.stderr)
            status = 1
            continue
        sys.stdout.write(result.stdout)
        sys.stderr.write(result.stderr)
        status = max(status, result.status)
    return status


def command(args) -> int:
    if args.farm_command in ("check", "compare"):
        return study(args)
    from .run import FarmError, FarmInputError, FarmOptions, render_frames

    options = FarmOptions(
        blend=args.blend,
        frames=args.frames,
        out=args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        threads=args.threads,
        split=args.split,
        retries=args.retries,
        overwrite=args.overwrite,
        samples=args.samples,
        overrides={
            name: getattr(args, name) for name in ("max_bounces", "mode", "seed", "resolution")
        },  # fmt: skip
        verbose=args.verbose,
    )
    try:
        summary = render_frames(options, log=lambda text: print(text, flush=True))
    except FarmError as exc:
        print(f"fast_lerp farm: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, FarmInputError) else 1
    for line in summary.lines():
        print(f"fast_lerp farm: {line}", flush=True)
    return 1 if summary.failed or summary.cancelled else 0
