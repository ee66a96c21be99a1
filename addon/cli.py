"""Command line: ``blender -c fast_lerp ...`` (registered) and ``./fast-lerp ...`` (bpy module).

    fast_lerp render SCENE.blend -o OUT.png [-o OUT.exr] [--samples N] [--mode paper|nee]
              [--max-bounces N] [--seed N] [--threads N] [--frame N] [--resolution WxH]
    fast_lerp export SCENE.blend -o SCENE.npz
    fast_lerp compare SCENE.blend --out DIR [--samples 16,32,64,128] [--reference-samples N]
              [--cycles-seeds N] [--series-seeds N] [--no-kernel-ggx] [--resolution WxH] [--max-bounces N]
              [--mode paper|nee] [--threads N]
    fast_lerp check SCENE.blend --reference REF.exr [--update] [--samples N] [--seed N]
              [--alpha A] [--difference DIFF.exr]
    fast_lerp fit BRDF.binary [--brdf-only]
    fast_lerp farm render SCENE.blend --out 'renders/####.exr' [--frames 1-250] [--split N]
              [--scheduler tcp://HOST:8786] [--workers N] [--overwrite] (addon/farm/command.py)

Exit status: 0 done (check: the render matches the reference), 1 the render or a
file failed (check: the render differs beyond noise), 2 bad arguments.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import threading

import bpy
from fastlerp_kernel import MAX_SAMPLES
from fastlerp_kernel.scene import MAX_PIXELS, MAX_RESOLUTION

from . import export, properties, session
from .compare.run import MAX_SERIES_SEEDS
from .farm import command as farm

FORMATS = {
    ".png": ("PNG", "16"),
    ".exr": ("OPEN_EXR", "32"),
    ".jpg": ("JPEG", "8"),
    ".jpeg": ("JPEG", "8"),
    ".tif": ("TIFF", "16"),
    ".tiff": ("TIFF", "16"),
}
BLENDER_MAX_FRAME = 1048574


class ArgumentError(Exception):
    """A bad command line: one line naming the argument, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse, reporting a bad argument as one line (ArgumentError) instead of usage + exit."""

    def error(self, message):
        raise ArgumentError(f"{self.prog}: {message}")


# ---- argument types: each checks its value completely, before anything is rendered ----


def _integer(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must lie in [{lo}, {hi}], got {value}")
        return value

    parse.__name__ = "integer"
    return parse


def _setting(name: str):
    """The range of the render setting ``scene.fast_lerp.<name>``, as the UI allows it."""
    rna = properties.FastLerpRenderSettings.bl_rna.properties[name]
    return _integer(rna.hard_min, rna.hard_max)


def _alpha(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"alpha must lie in (0, 1), got {text}")
    return value


def _resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"resolution must be WIDTHxHEIGHT, got {text!r}") from None
    if not (1 <= w <= MAX_RESOLUTION and 1 <= h <= MAX_RESOLUTION) or w * h > MAX_PIXELS:
        raise argparse.ArgumentTypeError(
            f"resolution {w}x{h}: each side must lie in [1, {MAX_RESOLUTION}] and the film "
            f"hold at most {MAX_PIXELS} pixels"
        )
    return w, h


def _samples(text: str) -> tuple[int, ...]:
    from .compare.run import parse_samples

    try:
        return parse_samples(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def writable(path: str, what: str) -> str:
    """``path`` unchanged if a file can be written there (its missing folders made);
    ArgumentTypeError naming the path otherwise. Leaves nothing behind."""
    full = os.path.abspath(path)
    if os.path.isdir(full):
        raise argparse.ArgumentTypeError(f"{what} {path!r} is a folder, not a file")
    if os.path.exists(full) and not os.access(full, os.W_OK):
        raise argparse.ArgumentTypeError(f"{what} {path!r} exists and is not writable")
    _writable_folder(os.path.dirname(full), path, what)
    return path


def _writable_folder(folder: str, path: str, what: str) -> None:
    """Raise unless a file can be made in ``folder`` or, where it does not exist yet, in its
    nearest existing parent (a probe file, removed at once: access() says yes to root)."""
    parent = folder
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise argparse.ArgumentTypeError(f"{what} {path!r}: {parent!r} is not a folder")
    try:
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{what} {path!r}: cannot write in {parent!r} ({exc.strerror or exc})"
        ) from None


def _image(text: str) -> str:
    if os.path.splitext(text)[1].lower() not in FORMATS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: the image format comes from the extension, one of {', '.join(FORMATS)}"
        )
    return writable(text, "output image")


def _exr(what: str):
    def parse(text: str) -> str:
        if os.path.splitext(text)[1].lower() != ".exr":
            raise argparse.ArgumentTypeError(f"{what} {text!r} must be an .exr file")
        return writable(text, what)

    return parse


def _scene_file(text: str) -> str:
    if os.path.splitext(text)[1].lower() != ".npz":
        raise argparse.ArgumentTypeError(f"scene file {text!r} must end in .npz")
    return writable(text, "scene file")


def _merl_file(text: str):
    """The MERL file read and checked (fastlerp_kernel.merl.MerlBRDF)."""
    from fastlerp_kernel import merl

    try:
        return merl.read(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _folder(text: str) -> str:
    full = os.path.abspath(text)
    if os.path.exists(full) and not os.path.isdir(full):
        raise argparse.ArgumentTypeError(f"output folder {text!r} is a file")
    _writable_folder(full, text, "output folder")
    return text


# ---- the commands' arguments ----------------------------------------------------------------


def _kernel_settings(parser, *names: str) -> None:
    """Options that override scene.fast_lerp settings of the same name (see _apply)."""
    helps = {
        "samples": "samples per pixel",
        "max_bounces": "largest number of bounces",
        "seed": "random seed",
        "threads": "CPU threads (0: all)",
    }
    for name in names:
        flag = "--" + name.replace("_", "-")
        parser.add_argument(flag, type=_setting(name), help=helps[name])
    parser.set_defaults(settings=names)


def _view_settings(parser) -> None:
    parser.add_argument("--mode", choices=("paper", "nee"), help="light transport mode")
    parser.add_argument("--sampler", choices=("sobol", "random"), help="sampling pattern")
    parser.add_argument("--resolution", type=_resolution, help="WIDTHxHEIGHT at 100%%")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="fast_lerp", description="Fast Lerp render engine")
    commands = parser.add_subparsers(dest="command", required=True)
    render = commands.add_parser("render", help="render a .blend file with Fast Lerp")
    render.add_argument("blend", help="the .blend file")
    render.add_argument("-o", "--output", action="append", required=True, type=_image,
                        help="image file to write (.png, .exr, .jpg, .tif); repeat for several")  # fmt: skip
    _kernel_settings(render, "samples", "max_bounces", "seed", "threads")
    _view_settings(render)
    render.add_argument("--frame", type=_integer(-BLENDER_MAX_FRAME, BLENDER_MAX_FRAME),
                        help="frame to render")  # fmt: skip
    exporter = commands.add_parser("export", help="write the Fast Lerp scene file of a .blend")
    exporter.add_argument("blend", help="the .blend file")
    exporter.add_argument(
        "-o", "--output", required=True, type=_scene_file, help="scene file (.npz)"
    )
    compare = commands.add_parser(
        "compare", help="render with FAST_LERP and Cycles; write report.json and report.html"
    )
    compare.add_argument("blend", help="the .blend file")
    compare.add_argument("--out", required=True, type=_folder,
                         help="folder for the report and its images")  # fmt: skip
    compare.add_argument("--samples", type=_samples, default=(16, 32, 64, 128),
                         help="sample counts of the trade curve, strictly increasing, comma separated")  # fmt: skip
    compare.add_argument("--reference-samples", type=_integer(0, MAX_SAMPLES), default=0,
                         help="samples of the converged references (default 16x the largest)")  # fmt: skip
    compare.add_argument("--cycles-seeds", type=_integer(2, MAX_SAMPLES), default=4,
                         help="each reference is this many renders of independent seeds")  # fmt: skip
    compare.add_argument("--series-seeds", type=_integer(1, MAX_SERIES_SEEDS), default=1,
                         help="each trade-curve point is this many renders of independent seeds "
                              "(its noise their mean squared error, its time their mean)")  # fmt: skip
    compare.add_argument("--no-kernel-ggx", action="store_true",
                         help="skip the kernel's GGX material (the sampler-only comparison)")  # fmt: skip
    _kernel_settings(compare, "max_bounces", "threads")
    _view_settings(compare)
    check = commands.add_parser(
        "check", help="render with a fixed seed and test it against a reference image"
    )
    check.add_argument("blend", help="the .blend file")
    check.add_argument("--reference", required=True, type=_exr("reference"),
                       help="reference image (.exr with variance)")  # fmt: skip
    check.add_argument("--update", action="store_true", help="rewrite the reference")
    check.add_argument("--samples", type=_setting("samples"),
                       help="samples per pixel (default: the reference's)")  # fmt: skip
    check.add_argument("--seed", type=_setting("seed"),
                       help="random seed (default: the reference's, else 0)")  # fmt: skip
    check.add_argument("--alpha", type=_alpha, default=None,
                       help="family-wise false-alarm rate of the test (default 0.001)")  # fmt: skip
    check.add_argument("--difference", type=_exr("difference image"),
                       help="difference image to write (.exr; default beside the reference)")  # fmt: skip
    fitter = commands.add_parser(
        "fit", help="fit a Fast Lerp material (colour, smoothness) to a measured BRDF"
    )
    fitter.add_argument("brdf", type=_merl_file, help="the measured BRDF (MERL .binary file)")
    fitter.add_argument("--brdf-only", action="store_true",
                        help="skip the refinement on rendered images (seconds, not a minute)")  # fmt: skip
    farm.add_parser(commands, _resolution, _setting, _integer)
    return parser


def _open(path: str) -> None:
    if not os.path.isfile(path):
        raise FileNotFoundError(f"no such .blend file: {path}")
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path))


def _apply(scene, args) -> None:
    """Set the scene's settings the command line gives (the others stay as saved)."""
    props = scene.fast_lerp
    for name in args.settings:
        value = getattr(args, name)
        if value is not None:
            setattr(props, name, value)
    if args.mode is not None:
        props.mode = args.mode.upper()
    if getattr(args, "sampler", None) is not None:
        props.sampler = args.sampler.upper()
    if args.resolution is not None:
        scene.render.resolution_x, scene.render.resolution_y = args.resolution
        scene.render.resolution_percentage = 100
    if getattr(args, "frame", None) is not None:
        scene.frame_set(args.frame)


def save_render(scene, path: str) -> None:
    """Save the Render Result to ``path`` in the format its extension names."""
    file_format, depth = FORMATS[os.path.splitext(path)[1].lower()]
    settings = scene.render.image_settings
    settings.file_format = file_format
    settings.color_depth = depth
    if file_format in ("PNG", "OPEN_EXR", "TIFF"):
        settings.color_mode = "RGBA"
    else:
        settings.color_mode = "RGB"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    bpy.data.images["Render Result"].save_render(filepath=os.path.abspath(path), scene=scene)


def command_render(args) -> int:
    _open(args.blend)
    scene = bpy.context.scene
    scene.render.engine = "FAST_LERP"
    _apply(scene, args)
    previous = signal.signal(signal.SIGINT, lambda *_: session.request_cancel())
    try:
        bpy.ops.render.render()
    finally:
        signal.signal(signal.SIGINT, previous)
    record = session.LAST_RENDER
    if record.error:
        print(f"fast_lerp: render failed: {record.error}", file=sys.stderr)
        return 1
    if record.cancelled:
        print(f"fast_lerp: cancelled after {record.samples} samples per pixel", file=sys.stderr)
    for path in args.output:
        save_render(scene, path)
        print(f"fast_lerp: wrote {path}")
    return 0


def command_export(args) -> int:
    _open(args.blend)
    exported = export.export_scene(bpy.context.evaluated_depsgraph_get())
    for message in exported.warnings:
        print(f"fast_lerp warning: {message}", file=sys.stderr)
    exported.scene.save(args.output)
    print(f"fast_lerp: wrote {exported.triangles} triangles to {args.output}")
    return 0


def command_compare(args) -> int:
    from .compare.run import CompareOptions, compare

    _open(args.blend)
    scene = bpy.context.scene
    _apply(scene, args)
    options = CompareOptions(
        samples=args.samples,
        reference_samples=args.reference_samples,
        cycles_seeds=args.cycles_seeds,
        kernel_ggx=not args.no_kernel_ggx,
        series_seeds=args.series_seeds,
    )
    from .compare.kernel import Cancelled

    interrupted = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: interrupted.set())
    steps = compare(scene, args.out, options, should_cancel=interrupted.is_set)
    try:
        while True:
            try:
                fraction, message = next(steps)
            except StopIteration as done:
                report = done.value
                break
            print(f"fast_lerp compare: [{fraction:6.1%}] {message}", flush=True)
    except Cancelled:
        print("fast_lerp compare: cancelled; no report written", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGINT, previous)
    image = report["image"]
    print(f"fast_lerp compare: relative error {image['relative_error']:.2%} "
          f"(noise floor {image['noise_floor']:.2%}), speed-up {image['equal_spp_speedup']:.2f}x "
          f"at equal samples, {image['equal_noise_speedup']:.2f}x at equal noise")  # fmt: skip
    for m in report["materials"]:
        s = "" if m["s"] is None else f" s={m['s']:g}"
        print(f"fast_lerp compare:   {m['name']}{s}: relative error {m['relative_error']:.2%}, "
              f"{m['equal_spp_speedup']:.2f}x / {m['equal_noise_speedup']:.2f}x")  # fmt: skip
    return 0


def command_check(args) -> int:
    from .regression import check_blend

    outcome = check_blend(args.blend, args.reference, samples=args.samples, seed=args.seed,
                          update=args.update, alpha=args.alpha, difference=args.difference)  # fmt: skip
    stream = sys.stdout if outcome.passed else sys.stderr
    print(f"fast_lerp check: {args.blend}: {outcome.message}", file=stream)
    if outcome.difference:
        print(f"fast_lerp check: difference image {outcome.difference}", file=stream)
    return 0 if outcome.passed else 1


def command_fit(args) -> int:
    from fastlerp_kernel import fit

    result = fit.fit_measured(args.brdf, images=not args.brdf_only,
                              log=lambda message: print(message, file=sys.stderr, flush=True))  # fmt: skip
    where = "rendered images" if result.stage == "images" else "the BRDF (no images rendered)"
    floor = f" (noise floor {result.noise_floor:.2%})" if result.stage == "images" else ""
    r, g, b = result.color
    print(f"fast_lerp fit: {args.brdf.path}: colour ({r:.4f}, {g:.4f}, {b:.4f}), smoothness "
          f"{result.smoothness:.4f}, relative error {result.residual:.2%}{floor} on {where}")  # fmt: skip
    return 0


COMMANDS = {
    "render": command_render,
    "export": command_export,
    "compare": command_compare,
    "check": command_check,
    "fit": command_fit,
    "farm": farm.command,
}


def run(argv: list[str]) -> int:
    """Run one command; the exit status is the return value."""
    try:
        args = build_parser().parse_args(argv)
        if args.command == "compare":
            from .compare.run import CompareOptions

            CompareOptions(args.samples, args.reference_samples, args.cycles_seeds).checked()
    except ArgumentError as exc:
        print(exc, file=sys.stderr)
        return 2
    except ValueError as exc:  # options that are bad together
        print(f"fast_lerp {args.command}: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    try:
        return COMMANDS[args.command](args)
    except (FileNotFoundError, RuntimeError, ValueError, OSError) as exc:
        print(f"fast_lerp: {exc}", file=sys.stderr)
        return 1


_handle = None


def register():
    global _handle
    register_cli = getattr(bpy.utils, "register_cli_command", None)
    if register_cli is not None:
        _handle = register_cli("fast_lerp", run)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
