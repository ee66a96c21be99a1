"""Render a scene with FAST_LERP and with Cycles and measure the speed/accuracy trade.

``compare(scene, out_dir, options)`` is a generator: it yields (fraction done,
message) after each render, so that the command line can print progress and the
operator can show it and stop between renders, and it returns the report (a
dict, also written to ``out_dir/report.json`` with ``report.html`` beside it).

What is rendered, at the scene's Fast Lerp settings (Max Bounces, mode, threads):

- FAST_LERP at each sample count of ``options.samples`` (as ``options.series_seeds``
  renders of independent seeds: each point's noise is their mean squared error, its
  time their mean time) and at a converged
  reference (``options.reference_samples``) as ``options.cycles_seeds`` renders of
  independent seeds, whose spread gives its per-pixel variance (the kernel's Sobol
  samples of one pixel are not independent: their own variance / count is only a
  bound, and an unbiased one is what each series' error has taken off);
- Cycles (every Fast Lerp node evaluates as its proxy there), its biasing
  defaults undone (cycles.py), at the same sample counts, and its converged
  reference as ``options.cycles_seeds`` renders of independent seeds, whose
  spread gives its per-pixel variance;
- the kernel's own GGX material in place of every Fast Lerp material, at the
  proxy roughness r(s), likewise: the same engine with the other sampler;
- per-material coverage masks (kernel.coverage).

Times are wall-clock seconds from scene to image measured in this run: FAST_LERP's
export, BVH build and render; Cycles' whole ``bpy.ops.render.render`` (sync, BVH,
render). The series renders use seeds independent of the references', come
after one untimed warm-up render of each engine, and are interleaved (FAST_LERP,
Cycles, kernel GGX at each sample count) so that the machine's load falls alike.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field

import bpy
import numpy as np

from .. import calibration, denoise
from . import cycles, kernel, metrics, report_files

ENGINES = ("fast_lerp", "cycles", "kernel_ggx")
ENGINE_LABELS = {"fast_lerp": "FAST_LERP", "cycles": "Cycles", "kernel_ggx": "kernel GGX"}
SERIES_SEED = 1
REFERENCE_SEED = 1000
# Series seeds run from SERIES_SEED up, below the references' REFERENCE_SEED.
MAX_SERIES_SEEDS = REFERENCE_SEED - SERIES_SEED


@dataclass
class CompareOptions:
    """What to render: series sample counts, the references, and the GGX variant."""

    samples: tuple[int, ...] = (16, 32, 64, 128)
    reference_samples: int = 0  # 0: 16 times the largest series count
    cycles_seeds: int = 4
    kernel_ggx: bool = True
    save_images: bool = True
    extra: dict = field(default_factory=dict)  # recorded in the report as given
    series_seeds: int = 1  # renders of independent seeds per series point

    def checked(self) -> CompareOptions:
        """A copy with the sample counts sorted; ValueError names a bad option."""
        samples = tuple(sorted(set(int(n) for n in self.samples)))
        if len(samples) < 2 or samples[0] < 1:
            raise ValueError(
                f"samples: give at least two positive sample counts, got {list(self.samples)}"
            )
        from fastlerp_kernel import MAX_SAMPLES

        reference = int(self.reference_samples) or 16 * samples[-1]
        if reference > MAX_SAMPLES:
            raise ValueError(
                f"reference samples ({reference}"
                f"{'' if self.reference_samples else ', 16x the largest series count'}) "
                f"exceed the kernel's limit of {MAX_SAMPLES}"
            )
        if reference <= samples[-1]:
            raise ValueError(
                f"reference samples ({reference}) must exceed the largest series count "
                f"({samples[-1]})"
            )
        if not 2 <= int(self.cycles_seeds) <= reference:
            raise ValueError(f"cycles seeds must lie in [2, {reference}], got {self.cycles_seeds}")
        if not 1 <= int(self.series_seeds) <= MAX_SERIES_SEEDS:
            raise ValueError(
                f"series seeds must lie in [1, {MAX_SERIES_SEEDS}], got {self.series_seeds}"
            )
        return CompareOptions(
            samples, reference, int(self.cycles_seeds), bool(self.kernel_ggx),
            bool(self.save_images), dict(self.extra), int(self.series_seeds),
        )  # fmt: skip


def parse_samples(text: str) -> tuple[int, ...]:
    """'16,32,64' -> (16, 32, 64): at least two counts, strictly increasing, each in
    [2, MAX_SAMPLES] (a render's variance needs two samples); ValueError names the bad entry."""
    from fastlerp_kernel import MAX_SAMPLES

    out = []
    for part in str(text).replace(" ", "").split(","):
        try:
            value = int(part)
        except ValueError:
            what = "an empty entry" if not part else f"{part!r} is not a whole number"
            raise ValueError(f"samples {text!r}: {what}") from None
        if not 2 <= value <= MAX_SAMPLES:
            raise ValueError(f"samples: {value} must lie in [2, {MAX_SAMPLES}]")
        if out and value <= out[-1]:
            raise ValueError(
                f"samples {text!r}: the counts must increase ({value} after {out[-1]})"
            )
        out.append(value)
    if len(out) < 2:
        raise ValueError(f"samples: give at least two sample counts, got {text!r}")
    return tuple(out)


def _crop(image: np.ndarray, film: dict) -> np.ndarray:
    """The render border's pixels of a full-frame kernel image (row 0 top)."""
    from fastlerp_kernel.packing import pixel_window

    x0, y0, x1, y1 = pixel_window(film)
    return image[y0:y1, x0:x1]


def _as_saved(image: np.ndarray) -> np.ndarray:
    """The image as its float32 EXR file holds it, so the report's numbers follow from the files."""
    return np.asarray(image, np.float32).astype(np.float64)


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [line.split(":", 1)[1].strip() for line in f if line.startswith("model name")]
        if names:
            cpu = names[0]
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical cores, {platform.system()}"


def _series_cost(options: CompareOptions) -> float:
    return float(options.series_seeds * sum(options.samples) + options.reference_samples)


def compare(scene, out_dir: str, options: CompareOptions, should_cancel=None):
    """Render and measure (see the module docstring); yields (fraction, message), returns the
    report. ExportError/ValueError name a scene or option that cannot be compared;
    kernel.Cancelled is raised soon after ``should_cancel()`` turns true."""
    options = options.checked()
    cancel = should_cancel or (lambda: False)
    if scene != bpy.context.scene:
        raise ValueError(f'compare renders the active scene; "{scene.name}" is not active')
    depsgraph = bpy.context.evaluated_depsgraph_get()
    exported = kernel.exported_scene(depsgraph)
    settings = exported.settings
    kernel_scene = exported.scene
    film = kernel_scene.film
    bounces, mode, threads = settings.max_bounces, settings.mode, settings.threads
    engines = [e for e in ENGINES if e != "kernel_ggx" or options.kernel_ggx]
    total = 1.0 + len(engines) * _series_cost(options) + options.samples[-1]
    done = 0.0

    def step(cost: float, message: str):
        nonlocal done
        if cancel():
            raise kernel.Cancelled("cancelled")
        done += cost
        return min(done / total, 1.0), message

    os.makedirs(out_dir, exist_ok=True)
    masks = _as_saved(_crop(kernel.coverage(kernel_scene, threads=threads), film))
    yield step(1.0, "material masks")

    # series[n]: the first seed's image (the report shows it); runs[n]: every seed's image and
    # seconds, which the noise and the times of the trade curve average.
    images: dict[str, dict] = {e: {"series": {}, "seconds": {}, "runs": {}} for e in engines}

    def record(engine: str, n: int, image: np.ndarray, seconds: float):
        runs = images[engine]["runs"].setdefault(n, [])
        runs.append((image, seconds))
        images[engine]["series"][n] = runs[0][0]
        images[engine]["seconds"][n] = float(np.mean([t for _, t in runs]))

    def variant(engine: str, exported_scene):
        return exported_scene if engine == "fast_lerp" else kernel.with_ggx(exported_scene)

    def kernel_series(engine: str, n: int, seed: int):
        start = time.perf_counter()
        scene_n = variant(engine, kernel.exported_scene(depsgraph).scene)
        export_seconds = time.perf_counter() - start
        image, _, seconds = kernel.render(scene_n, n, seed, bounces, mode, threads, cancel)
        record(engine, n, _as_saved(_crop(image, film)), export_seconds + seconds)
        return step(n, f"{ENGINE_LABELS[engine]} {n} samples: {export_seconds + seconds:.2f} s")

    def kernel_reference(engine: str):
        per_seed = max(1, options.reference_samples // options.cycles_seeds)
        stack = []
        for k in range(options.cycles_seeds):
            image, _, seconds = kernel.render(
                variant(engine, kernel_scene), per_seed, REFERENCE_SEED + k, bounces, mode,
                threads, cancel,
            )  # fmt: skip
            stack.append(_crop(image, film))
            yield step(per_seed, f"{ENGINE_LABELS[engine]} reference, seed {k + 1}/"
                       f"{options.cycles_seeds}: {seconds:.1f} s")  # fmt: skip
        stack = np.stack(stack)
        images[engine]["reference"] = _as_saved(stack.mean(axis=0))
        images[engine]["variance"] = _as_saved(stack.var(axis=0, ddof=1) / len(stack))

    def cycles_series(n: int, seed: int):
        with cycles.unbiased_settings(scene, bounces):
            image, seconds = cycles.render(scene, n, seed)
        record("cycles", n, _as_saved(image[..., :3]), seconds)
        return step(n, f"Cycles {n} samples: {seconds:.2f} s")

    def cycles_reference():
        per_seed = max(1, options.reference_samples // options.cycles_seeds)
        stack = []
        for k in range(options.cycles_seeds):
            with cycles.unbiased_settings(scene, bounces):
                image, seconds = cycles.render(scene, per_seed, REFERENCE_SEED + k)
            stack.append(image[..., :3].astype(np.float64))
            yield step(per_seed, f"Cycles reference, seed {k + 1}/{options.cycles_seeds}: "
                       f"{seconds:.1f} s")  # fmt: skip
        stack = np.stack(stack)
        images["cycles"]["reference"] = _as_saved(stack.mean(axis=0))
        images["cycles"]["variance"] = _as_saved(stack.var(axis=0, ddof=1) / len(stack))

    def denoised_series():
        """FAST_LERP at the largest series count, raw and denoised (OIDN, albedo and normal)."""
        n = options.samples[-1]
        raw, albedo, normal = kernel.render_with_passes(kernel_scene, n, SERIES_SEED, bounces,
                                                        mode, threads)  # fmt: skip
        try:
            clean = denoise.denoise(raw, albedo, normal)
            images["fast_lerp"]["raw"] = _as_saved(_crop(raw[..., :3], film))
            images["fast_lerp"]["denoised"] = _as_saved(_crop(clean[..., :3], film))
            return step(n, f"FAST_LERP {n} samples denoised")
        except denoise.DenoiseError as exc:
            images["fast_lerp"]["denoise_error"] = str(exc)
            return step(n, f"FAST_LERP not denoised: {exc}")

    # Untimed warm-up renders, then the series interleaved so that a change in the machine's
    # load during the run falls on every engine alike.
    kernel.render(kernel_scene, 1, SERIES_SEED, bounces, mode, threads)
    with cycles.unbiased_settings(scene, bounces):
        cycles.render(scene, 1, SERIES_SEED)
    for n in options.samples:
        for seed in range(SERIES_SEED, SERIES_SEED + options.series_seeds):
            yield kernel_series("fast_lerp", n, seed)
            yield cycles_series(n, seed)
            if options.kernel_ggx:
                yield kernel_series("kernel_ggx", n, seed)
    yield denoised_series()
    yield from kernel_reference("fast_lerp")
    yield from cycles_reference()
    if options.kernel_ggx:
        yield from kernel_reference("kernel_ggx")
    shape = images["fast_lerp"]["reference"].shape
    if images["cycles"]["reference"].shape != shape:
        raise ValueError(
            f"Cycles rendered {images['cycles']['reference'].shape[:2]} pixels, FAST_LERP {shape[:2]}"
        )

    result = build_report(scene, exported, options, images, masks)
    report_files.write(out_dir, result, images, masks, options.save_images)
    yield 1.0, f"wrote {os.path.join(out_dir, 'report.html')}"
    return result


def run_to_end(steps, on_progress) -> dict:
    """Drive the steps of compare() to the end, calling on_progress(fraction, message) at
    each, and return the report (for callers that block: the command line, benchmarks)."""
    while True:
        try:
            fraction, message = next(steps)
        except StopIteration as done:
            return done.value
        on_progress(fraction, message)


def engine_series(images: dict, engine: str, weight) -> dict:
    """Sample counts, seconds and relative RMSE against the engine's own reference (less the
    reference's own noise; ``relative_rmse_raw`` keeps it), each point over its seeds' renders."""
    data = images[engine]
    samples = sorted(data["series"])
    ref, ref_var = data["reference"], data["variance"]
    runs = {n: data.get("runs", {}).get(n) or [(data["series"][n], 0.0)] for n in samples}
    return {
        "samples": samples,
        "seeds": [len(runs[n]) for n in samples],
        "seconds": [float(data["seconds"][n]) for n in samples],
        "relative_rmse": [
            metrics.relative_rmse([a for a, _ in runs[n]], ref, weight, ref_var) for n in samples
        ],
        "relative_rmse_raw": [
            metrics.relative_rmse([a for a, _ in runs[n]], ref, weight) for n in samples
        ],
    }


def speedups(fast: dict, other: dict) -> dict:
    """Speed-ups of ``fast`` over ``other``: at equal samples (per count, and at the largest)
    and at equal noise (the other's time to reach fast's noise at its largest count)."""
    per_count = [o / f for f, o in zip(fast["seconds"], other["seconds"], strict=True)]
    speedup, level, extrapolated = metrics.equal_noise_speedup(
        fast["seconds"], fast["relative_rmse"], other["seconds"], other["relative_rmse"]
    )
    return {
        "equal_spp_speedup": per_count[-1],
        "equal_spp_speedups": per_count,
        "equal_noise_speedup": speedup,
        "equal_noise_level": level,
        "equal_noise_extrapolated": extrapolated,
    }


def measure(images: dict, weight, engines) -> dict:
    """Every metric of one region (a material's mask or the whole image)."""
    fl, cy = images["fast_lerp"], images["cycles"]
    out = {
        "relative_error": metrics.relative_error(fl["reference"], cy["reference"], weight),
        "noise_floor": metrics.noise_floor(fl["variance"], cy["variance"], cy["reference"], weight),
        "engines": {e: engine_series(images, e, weight) for e in engines},
    }
    out.update(speedups(out["engines"]["fast_lerp"], out["engines"]["cycles"]))
    if "kernel_ggx" in out["engines"]:
        out["kernel_ggx"] = speedups(out["engines"]["fast_lerp"], out["engines"]["kernel_ggx"])
    return out


def denoised_errors(images: dict, samples: int) -> dict:
    """FAST_LERP's raw and denoised image at ``samples`` against Cycles' converged reference."""
    fl, reference = images["fast_lerp"], images["cycles"]["reference"]
    if "denoised" not in fl:
        return {"samples": samples, "error": fl.get("denoise_error", "not rendered")}
    out = {"samples": samples, "error": None}
    for name in ("raw", "denoised"):
        out[f"relative_error_{name}"] = metrics.relative_error(fl[name], reference)
        out[f"relative_rmse_{name}"] = metrics.relative_rmse(fl[name], reference)
    return out


def build_report(scene, exported, options, images, masks) -> dict:
    engines = [e for e in ENGINES if e in images]
    materials = []
    for index, material in enumerate(exported.scene.materials):
        weight = masks[..., index]
        pixels = float(weight.sum())
        if pixels <= 0.0:
            continue
        entry = {
            "name": material.get("name", f"material {index}"),
            "index": index,
            "type": material["type"],
            "s": material.get("smoothness") if material["type"] == "lerp" else None,
            "proxy": None,
            "pixels": pixels,
        }
        if material["type"] == "lerp":
            s = material["smoothness"]
            # Cycles renders the cap proxy: (weight, kind, (size, ramp, bend) of a cap).
            entry["proxy"] = {
                "table": calibration.VERSION,
                "lobes_at_normal_incidence": calibration.CAP_TABLE.terms(s, 1.0),
                "lobes_at_60_degrees": calibration.CAP_TABLE.terms(s, 0.5),
            }
        entry.update(measure(images, weight, engines))
        materials.append(entry)
    settings = exported.settings
    height, width = images["fast_lerp"]["reference"].shape[:2]
    return {
        "scene": bpy.data.filepath or "(unsaved)",
        "blender": bpy.app.version_string,
        "machine": _machine(),
        "resolution": [width, height],
        "max_bounces": settings.max_bounces,
        "mode": settings.mode,
        "samples": list(options.samples),
        "reference_samples": options.reference_samples,
        "cycles_reference_seeds": options.cycles_seeds,
        "series_seeds": options.series_seeds,
        "engines": {e: ENGINE_LABELS[e] for e in engines},
        "warnings": list(exported.warnings),
        "options": options.extra,
        "image": measure(images, None, engines),
        "denoised": denoised_errors(images, options.samples[-1]),
        "materials": materials,
        "definitions": {
            "relative_error": "sum|FAST_LERP - Cycles| / sum|Cycles|, converged references, "
            "coverage-weighted over the material's pixels",
            "noise_floor": "the relative error two renders of one image would show from their "
            "noise alone: sqrt(2/pi) sum sigma / sum|Cycles|",
            "relative_rmse": "sqrt((sum (image - own reference)^2 - sum var(reference)) / "
            "sum reference^2): the image's noise, the reference's own noise taken off",
            "seconds": "wall time from scene to image, measured in this run (the mean over the "
            "series seeds)",
            "equal_spp_speedup": "Cycles seconds / FAST_LERP seconds at the largest sample count",
            "equal_noise_speedup": "Cycles seconds to reach FAST_LERP's relative RMSE at the "
            "largest sample count (log-log interpolation on its trade curve) / FAST_LERP seconds",
            "kernel_ggx": "the same speed-ups of FAST_LERP over the kernel's GGX material at the "
            "proxy roughness on the same scene",
        },
    }
