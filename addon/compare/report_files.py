"""The files of a comparison: report.json, the images (OpenImageIO), plots (matplotlib), report.html.

Every image the numbers come from is saved under ``images/`` as 32-bit float EXR,
so the report can be recomputed from the files alone: the converged references and
their per-pixel variance, each series render, and each material's coverage mask.
The difference map is a false-colour image of |FAST_LERP - Cycles| relative to the
mean of Cycles' image, with a colour bar giving its scale.
"""

from __future__ import annotations

import html
import json
import math
import os

import numpy as np

# Colour map from black through purple and orange to pale yellow (after matplotlib's inferno).
FALSE_COLOUR = np.array(
    [
        [0.001, 0.000, 0.014],
        [0.159, 0.044, 0.329],
        [0.397, 0.083, 0.433],
        [0.623, 0.165, 0.388],
        [0.831, 0.283, 0.259],
        [0.962, 0.490, 0.083],
        [0.982, 0.756, 0.160],
        [0.988, 0.998, 0.645],
    ]
)
SCALE_BAR_SIZE = (256, 16)


def false_colour(values: np.ndarray, vmax: float) -> np.ndarray:
    """(H, W) values in [0, vmax] as linear RGB through FALSE_COLOUR (sRGB-encoded stops)."""
    t = np.clip(np.asarray(values, np.float64) / max(vmax, 1e-30), 0.0, 1.0)
    x = t * (len(FALSE_COLOUR) - 1)
    i = np.minimum(x.astype(int), len(FALSE_COLOUR) - 2)
    f = (x - i)[..., None]
    encoded = (1.0 - f) * FALSE_COLOUR[i] + f * FALSE_COLOUR[i + 1]
    # The stops are display values: undo the sRGB curve the PNG writer applies.
    return np.where(encoded <= 0.04045, encoded / 12.92, ((encoded + 0.055) / 1.055) ** 2.4)


def difference_map(fast_lerp: np.ndarray, cycles: np.ndarray) -> tuple[np.ndarray, float]:
    """Per-pixel |A - B| (channel mean) over the mean of |B|: its mean is the relative error.
    Returns (map, the scale's top: the 99th percentile, at least 1e-6)."""
    scale = float(np.mean(np.abs(cycles)))
    d = np.mean(np.abs(fast_lerp - cycles), axis=2) / (scale if scale > 0 else 1.0)
    return d, max(float(np.percentile(d, 99)), 1e-6)


def region_box(mask: np.ndarray) -> list[float] | None:
    """[left, top, right, bottom] of the pixels a material covers for the most part, as
    fractions of the image's width and height (None where it covers none)."""
    rows, cols = np.nonzero(np.asarray(mask) >= 0.5)
    if len(rows) == 0:
        return None
    height, width = mask.shape
    return [cols.min() / width, rows.min() / height, (cols.max() + 1) / width,
            (rows.max() + 1) / height]  # fmt: skip


def _write(path: str, image: np.ndarray) -> None:
    from fastlerp_kernel.image_io import write_image

    write_image(path, np.asarray(image, np.float32))


def save_images(out_dir: str, report: dict, images: dict, masks: np.ndarray, series: bool) -> dict:
    """Write the images; returns the file names (relative to out_dir) the report lists."""
    folder = os.path.join(out_dir, "images")
    os.makedirs(folder, exist_ok=True)
    files: dict = {"references": {}, "variances": {}, "series": {}, "series_seeds": {}, "masks": {}}
    for engine, data in images.items():
        name = f"images/{engine}_reference.exr"
        _write(os.path.join(out_dir, name), data["reference"])
        files["references"][engine] = name
        name = f"images/{engine}_reference_variance.exr"
        _write(os.path.join(out_dir, name), data["variance"])
        files["variances"][engine] = name
        if series:
            files["series"][engine] = {}
            files["series_seeds"][engine] = {}
            for n, image in sorted(data["series"].items()):
                name = f"images/{engine}_{n}.exr"
                _write(os.path.join(out_dir, name), image)
                files["series"][engine][str(n)] = name
                # every seed's render of the point (the first is the one above)
                names = [name]
                for k, (extra, _) in enumerate(data.get("runs", {}).get(n, [])[1:], start=2):
                    names.append(f"images/{engine}_{n}_seed{k}.exr")
                    _write(os.path.join(out_dir, names[-1]), extra)
                files["series_seeds"][engine][str(n)] = names
    for material in report["materials"]:
        name = f"images/mask_{material['index']}.exr"
        _write(os.path.join(out_dir, name), masks[..., material["index"]])
        files["masks"][str(material["index"])] = name
        material["mask"] = name
        material["box"] = region_box(masks[..., material["index"]])
    fl, cy = images["fast_lerp"]["reference"], images["cycles"]["reference"]
    _write(os.path.join(out_dir, "fast_lerp.png"), fl)
    _write(os.path.join(out_dir, "cycles.png"), cy)
    _write(os.path.join(out_dir, "images/difference.exr"), np.abs(fl - cy))
    d, vmax = difference_map(fl, cy)
    _write(os.path.join(out_dir, "difference.png"), false_colour(d, vmax))
    ramp = np.tile(np.linspace(0.0, 1.0, SCALE_BAR_SIZE[0]), (SCALE_BAR_SIZE[1], 1))
    _write(os.path.join(out_dir, "difference_scale.png"), false_colour(ramp, 1.0))
    if "denoised" in images["fast_lerp"]:
        for key in ("raw", "denoised"):
            _write(os.path.join(out_dir, f"fast_lerp_{key}.png"), images["fast_lerp"][key])
            _write(os.path.join(out_dir, f"images/fast_lerp_{key}.exr"), images["fast_lerp"][key])
            files[key] = f"fast_lerp_{key}.png"
            files[f"{key}_exr"] = f"images/fast_lerp_{key}.exr"
    files.update(
        fast_lerp="fast_lerp.png",
        cycles="cycles.png",
        difference="difference.png",
        difference_exr="images/difference.exr",
        difference_scale="difference_scale.png",
        difference_scale_max=vmax,
    )
    return files


def plot_trade_curves(out_dir: str, report: dict) -> tuple[list[str], str | None]:
    """Relative RMSE against seconds (log-log) for each engine, one PNG per region
    (trade_curves_N.png; the page wraps them). Returns (the file names, None), or
    ([], why not) when matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib import pyplot as plt
        from matplotlib import ticker
    except ImportError as exc:
        return [], f"matplotlib is not installed in this Python ({exc}); the plots are left out"
    regions = [("whole image", report["image"])] + [
        (f"{m['name']}" + (f" (s = {m['s']:g})" if m["s"] is not None else ""), m)
        for m in report["materials"]
    ]
    styles = {"fast_lerp": ("C0", "o"), "cycles": ("C3", "s"), "kernel_ggx": ("C2", "^")}
    names = []
    for index, (title, region) in enumerate(regions):
        fig, ax = plt.subplots(figsize=(4.4, 3.4))
        for engine, series in region["engines"].items():
            colour, marker = styles.get(engine, ("k", "x"))
            ax.loglog(series["seconds"], series["relative_rmse"], marker=marker, color=colour,
                      label=report["engines"].get(engine, engine))  # fmt: skip
            for n, t, e in zip(
                series["samples"], series["seconds"], series["relative_rmse"], strict=True
            ):
                ax.annotate(str(n), (t, e), fontsize=7, color=colour, xytext=(3, 3),
                            textcoords="offset points")  # fmt: skip
        # At most about five labelled ticks a decade, plain numbers, no minor labels.
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(ticker.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0), numticks=6))
            axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:.3g}"))
            axis.set_minor_formatter(ticker.NullFormatter())
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("seconds (wall time)", fontsize=9)
        ax.set_ylabel("relative RMSE", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        name = f"trade_curves_{index}.png"
        fig.savefig(os.path.join(out_dir, name), dpi=110)
        plt.close(fig)
        names.append(name)
    return names, None


def nan_to_none(value):
    """JSON has no NaN: NaN and infinities become null, recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: nan_to_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [nan_to_none(v) for v in value]
    return value


def _percent(x) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.2%}"


def _times(x) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.2f}x"


def _row(name: str, s, region: dict) -> str:
    ggx = region.get("kernel_ggx", {})
    mark = " (extrapolated)" if region.get("equal_noise_extrapolated") else ""
    cells = [
        html.escape(name),
        "" if s is None else f"{s:g}",
        _percent(region["relative_error"]),
        _percent(region["noise_floor"]),
        _times(region["equal_spp_speedup"]),
        _times(region["equal_noise_speedup"]) + mark,
        _times(ggx.get("equal_spp_speedup")),
        _times(ggx.get("equal_noise_speedup")),
    ]
    return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"


def _denoised_html(report: dict, width: int, height: int) -> str:
    """The raw and the denoised FAST_LERP image side by side, with their errors."""
    d, files = report.get("denoised") or {}, report["files"]
    if not d:
        return ""
    if d.get("error"):
        return f"<p>Denoised image: not made ({html.escape(d['error'])}).</p>"
    caption = "{} samples{}: relative error {} / relative RMSE {} against Cycles (converged)"
    zoom = max(1, 384 // max(width, height))
    return "".join(
        f'<figure><img class="px" src="{files[key]}" width="{width * zoom}" '
        f'height="{height * zoom}">'
        "<figcaption>"
        + caption.format(
            d["samples"],
            label,
            _percent(d[f"relative_error_{key}"]),
            _percent(d[f"relative_rmse_{key}"]),
        )  # fmt: skip
        + "</figcaption></figure>"
        for key, label in (("raw", ""), ("denoised", ", denoised (OIDN)"))
    )


def _region_marks(report: dict) -> str:
    """Labelled outlines of each material's region over an image (positions in percent)."""
    marks = []
    for m in report["materials"]:
        box = m.get("box")
        if box is None:
            continue
        left, top, right, bottom = (100.0 * v for v in box)
        label = html.escape(m["name"]) + ("" if m["s"] is None else f" (s = {m['s']:g})")
        marks.append(
            f'<div class="region" style="left:{left:.2f}%;top:{top:.2f}%;'
            f'width:{right - left:.2f}%;height:{bottom - top:.2f}%"><span>{label}</span></div>'
        )
    return "".join(marks)


PAGE_STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em; }
img.px { image-rendering: pixelated; }
.stage { position: relative; width: min(100%, 960px); line-height: 0; cursor: pointer; }
.stage img { width: 100%; height: auto; display: block; }
.region { position: absolute; border: 2px dashed #fff; outline: 1px solid #000;
  box-sizing: border-box; pointer-events: none; }
.region span { position: absolute; left: 0; top: 0; background: rgba(0, 0, 0, 0.65); color: #fff;
  font-size: 13px; line-height: 1.3; padding: 1px 4px; white-space: nowrap; }
.hide-regions .region { display: none; }
.controls { margin: 0.5em 0; display: flex; flex-wrap: wrap; gap: 0.5em; align-items: center; }
.controls button { font-size: 15px; padding: 4px 12px; }
.controls button.on { background: #1d4e89; color: #fff; }
.caption { font-size: 90%; margin: 0.3em 0 1.2em 0; }
.panels { display: flex; flex-wrap: wrap; gap: 1em; }
.panels img { max-width: 100%; height: auto; }
.scroll { max-width: 100%; overflow-x: auto; }
table { border-collapse: collapse; } td, th { border: 1px solid #ccc; padding: 2px 6px; }
.scale { display: flex; justify-content: space-between; width: 256px; font-size: 80%; }
"""

# The A/B flip: the buttons, a click on the image or the F key swap FAST_LERP and Cycles.
PAGE_SCRIPT = """
(function () {
  var image = document.getElementById("ab-image"), caption = document.getElementById("ab-caption");
  var buttons = document.querySelectorAll("button[data-src]");
  function show(button) {
    image.src = button.dataset.src; image.alt = button.dataset.caption;
    caption.textContent = button.dataset.caption;
    buttons.forEach(function (b) { b.classList.toggle("on", b === button); });
  }
  function flip() { show(buttons[buttons[0].classList.contains("on") ? 1 : 0]); }
  buttons.forEach(function (b) { b.addEventListener("click", function () { show(b); }); });
  document.getElementById("ab").addEventListener("click", flip);
  document.addEventListener("keydown", function (e) { if (e.key === "f" || e.key === "F") flip(); });
  document.getElementById("regions").addEventListener("change", function (e) {
    document.body.classList.toggle("hide-regions", !e.target.checked);
  });
})();
"""


def write_html(path: str, report: dict, plot_note: str | None) -> None:
    files = report["files"]
    width, height = report["resolution"]
    rows = [_row("whole image", None, report["image"])] + [
        _row(m["name"], m["s"], m) for m in report["materials"]
    ]
    series_rows = []
    for region_name, region in [("whole image", report["image"])] + [
        (m["name"], m) for m in report["materials"]
    ]:
        for engine, series in region["engines"].items():
            cells = " ".join(
                f"{n}: {t:.2f} s / {_percent(e)}"
                for n, t, e in zip(
                    series["samples"], series["seconds"], series["relative_rmse"], strict=True
                )
            )
            series_rows.append(
                f"<tr><td>{html.escape(region_name)}</td>"
                f"<td>{html.escape(report['engines'][engine])}</td><td>{cells}</td></tr>"
            )
    vmax = files["difference_scale_max"]
    panels = "".join(
        f'<img src="{name}" alt="relative RMSE against seconds, panel {i + 1}">'
        for i, name in enumerate(files.get("trade_curves", []))
    )
    plot = (
        f"<p>{html.escape(plot_note)}</p>" if plot_note else f'<div class="panels">{panels}</div>'
    )
    warnings = "".join(f"<li>{html.escape(w)}</li>" for w in report["warnings"])
    marks = _region_marks(report)
    fl_caption = "FAST_LERP (converged)"
    cy_caption = "Cycles with the Fast Lerp node's proxy (converged)"
    text = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><meta name="viewport" content="width=device-width">
<title>Fast Lerp vs Cycles: {html.escape(report['scene'])}</title>
<style>{PAGE_STYLE}</style></head><body>
<h1>FAST_LERP against Cycles</h1>
<p>{html.escape(report['scene'])}: {width} x {height} pixels, Max Bounces {report['max_bounces']},
Fast Lerp mode {html.escape(report['mode'])}; series at {report['samples']} samples, references at
{report['reference_samples']} samples (Cycles: {report['cycles_reference_seeds']} seeds); each
series point over {report.get('series_seeds', 1)} seed(s).
Blender {html.escape(report['blender'])} on {html.escape(report['machine'])}.</p>
<h2>Renders</h2>
<div class="controls">
<button type="button" class="on" data-src="{files['fast_lerp']}" data-caption="{fl_caption}">FAST_LERP</button>
<button type="button" data-src="{files['cycles']}" data-caption="{cy_caption}">Cycles (proxy)</button>
<label><input type="checkbox" id="regions" checked> mark material regions</label>
<span>click the image or press F to flip</span>
</div>
<div class="stage" id="ab"><img class="px" id="ab-image" src="{files['fast_lerp']}"
 width="{width}" height="{height}" alt="{fl_caption}">{marks}</div>
<p class="caption" id="ab-caption">{fl_caption}</p>
<div class="stage" id="difference"><img class="px" src="{files['difference']}"
 width="{width}" height="{height}" alt="difference map">{marks}</div>
<p class="caption">|FAST_LERP - Cycles| / mean(Cycles), at the same zoom<br>
<img src="{files['difference_scale']}" width="256" height="16" alt="colour scale"><br>
<span class="scale"><span>0</span><span>{vmax / 2:.3g}</span><span>{vmax:.3g}</span></span></p>
<div class="panels">{_denoised_html(report, width, height)}</div>
<h2>Accuracy and speed</h2>
<div class="scroll"><table><tr><th>region</th><th>s</th><th>relative error</th><th>noise floor</th>
<th>speed-up, equal samples</th><th>speed-up, equal noise</th>
<th>vs kernel GGX, equal samples</th><th>vs kernel GGX, equal noise</th></tr>
{''.join(rows)}</table></div>
<p>Speed-ups are Cycles' (or the kernel GGX's) time over FAST_LERP's: above 1, FAST_LERP is
faster. Equal samples: at {report['samples'][-1]} samples per pixel. Equal noise: the time the
other engine needs to reach FAST_LERP's relative RMSE at {report['samples'][-1]} samples,
interpolated on its trade curve. The noise floor is the relative error the references' own
noise accounts for.</p>
<h2>Trade curves</h2>
{plot}
<h2>Series</h2>
<div class="scroll"><table><tr><th>region</th><th>engine</th><th>samples: seconds / relative RMSE</th></tr>
{''.join(series_rows)}</table></div>
{'<h2>Export warnings</h2><ul>' + warnings + '</ul>' if warnings else ''}
<p>Numbers: <a href="report.json">report.json</a>; images: <code>images/</code>.</p>
<script>{PAGE_SCRIPT}</script>
</body></html>
"""
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def write(out_dir: str, report: dict, images: dict, masks: np.ndarray, series: bool) -> None:
    """Write images, plots, report.json and report.html into out_dir (report gets 'files')."""
    report["files"] = save_images(out_dir, report, images, masks, series)
    panels, note = plot_trade_curves(out_dir, report)
    report["files"]["trade_curves"] = panels
    report["plot_note"] = note
    with open(os.path.join(out_dir, "report.json"), "w", encoding="utf-8") as f:
        json.dump(nan_to_none(report), f, indent=1)
    write_html(os.path.join(out_dir, "report.html"), report, note)
