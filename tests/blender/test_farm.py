"""The render farm (``fast_lerp farm render``) on local Dask clusters of two workers.

Every run is the command line a user types, in a subprocess with its own HOME:
a two-worker local cluster renders a small animated scene, and each frame is
compared with the one-process render (``fast_lerp render --frame N``) of the
same file: bit for bit for whole frames, to the merge's float32 rounding
(fastlerp_kernel.merge.merge_relative_error) for frames split into sample ranges.
"""

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time

import bpy
import numpy as np
import pytest
from conftest import ROOT
from fastlerp_kernel.merge import merge_relative_error

from bench.scenes import bpy_scene

FRAMES = (1, 2, 3, 4)
SAMPLES = 12
SPLIT_SAMPLES = 24


def run(tmp, *args, timeout=240, **popen):
    env = dict(os.environ, HOME=str(tmp / "home"))
    return subprocess.run([os.path.join(ROOT, "fast-lerp"), *args], capture_output=True,
                          text=True, timeout=timeout, env=env, **popen)  # fmt: skip


def read_exr(path) -> np.ndarray:
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        pixels = np.empty(image.size[0] * image.size[1] * 4, np.float32)
        image.pixels.foreach_get(pixels)
        return pixels
    finally:
        bpy.data.images.remove(image)


@pytest.fixture(scope="module")
def animation(extension, tmp_path_factory):
    """(folder, .blend, one-process renders: frame -> EXR, and frame 2 at SPLIT_SAMPLES)."""
    tmp = tmp_path_factory.mktemp("farm")
    blend = tmp / "anim.blend"
    bpy_scene.rolling_ball(str(blend), 24, 16, SAMPLES, len(FRAMES))
    singles = {f: tmp / "single" / f"{f:04d}.exr" for f in FRAMES}
    singles["split"] = tmp / "single" / "split.exr"
    calls = [["render", str(blend), "--frame", str(f), "-o", str(singles[f])] for f in FRAMES]
    calls.append(["render", str(blend), "--frame", "2", "--samples", str(SPLIT_SAMPLES),
                  "-o", str(singles["split"])])  # fmt: skip
    script = (
        "import addon; addon.register()\n"
        "from addon import cli\n"
        f"for call in {calls!r}:\n"
        "    assert cli.run(call) == 0, call\n"
    )
    env = dict(os.environ, HOME=str(tmp / "home"), PYTHONPATH=ROOT)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=240, env=env)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    return tmp, blend, singles


def temporaries(folder):
    return [n for n in os.listdir(folder) if ".farm-" in n]


def test_two_workers_render_each_frame_as_one_process_does(animation):
    tmp, blend, singles = animation
    out = tmp / "frames"
    done = run(tmp, "farm", "render", str(blend), "--frames", "1-4", "--out",
               str(out / "####.exr"), "--workers", "2")  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert "2 workers, dashboard http" in done.stdout
    assert "frames: 4 rendered, 0 already done, 0 failed of 4" in done.stdout
    for frame in FRAMES:
        np.testing.assert_array_equal(read_exr(out / f"{frame:04d}.exr"), read_exr(singles[frame]))
    assert not np.array_equal(read_exr(out / "0001.exr"), read_exr(out / "0004.exr"))
    assert temporaries(out) == []


def test_split_into_three_sample_ranges_equals_one_render_to_the_merge_rounding(animation):
    tmp, blend, singles = animation
    out = tmp / "split"
    done = run(tmp, "farm", "render", str(blend), "--frames", "2", "--samples",
               str(SPLIT_SAMPLES), "--split", "3", "--out", str(out / "####.exr"),
               "--workers", "2")  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert "3 tasks" in done.stdout
    merged, one = read_exr(out / "0002.exr"), read_exr(singles["split"])
    assert np.all(np.abs(merged - one) <= merge_relative_error(SPLIT_SAMPLES) * np.abs(one))
    other = read_exr(singles[2])  # the first 12 of the same samples: far outside the bound
    assert not np.all(np.abs(other - one) <= merge_relative_error(SPLIT_SAMPLES) * np.abs(one))


def farm_command(tmp, blend, out, samples: int) -> list[str]:
    """A verbose farm render of every frame on two local workers (it logs the workers' pids)."""
    return [os.path.join(ROOT, "fast-lerp"), "farm", "render", str(blend), "--out",
            str(out / "####.exr"), "--workers", "2", "--samples", str(samples), "--verbose"]  # fmt: skip


def start_farm(command, tmp, stderr=subprocess.PIPE) -> subprocess.Popen:
    env = dict(os.environ, HOME=str(tmp / "home"))
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=stderr, text=True, env=env)


def test_a_worker_killed_mid_frame_is_retried_and_a_rerun_renders_nothing(animation):
    """The worker rendering frame 3 is killed a tenth of a second into it (its frame
    takes a few seconds even on an idle machine): the run still writes every frame,
    frame 3 again on a worker, and leaves no partial file."""
    tmp, blend, _ = animation
    out = tmp / "killed"
    command = farm_command(tmp, blend, out, 4096)
    farm = start_farm(command, tmp)
    lines, killed = [], []
    errors = []
    threading.Thread(target=lambda: errors.append(farm.stderr.read()), daemon=True).start()
    try:
        for line in farm.stdout:
            lines.append(line)
            started = re.search(r"frame 3 part 1: start \(pid (\d+)\)", line)
            if started and not killed:
                time.sleep(0.1)
                os.kill(int(started[1]), signal.SIGKILL)
                killed.append(int(started[1]))
        farm.wait(timeout=240)
    finally:
        if farm.poll() is None:
            farm.kill()
    log = "".join(lines)
    assert killed, log
    assert farm.returncode == 0, log + "".join(errors)[-3000:]
    assert "frame 3 part 1: its worker died; retrying" in log
    assert "frame 3 part 1: done" in log.split("its worker died")[-1]  # done after the kill
    assert "frames: 4 rendered, 0 already done, 0 failed of 4; 5 tasks, 1 retries" in log
    assert sorted(os.listdir(out)) == [f"{f:04d}.exr" for f in FRAMES]
    assert all(read_exr(out / f"{f:04d}.exr").max() > 0 for f in FRAMES)
    times = {f: os.stat(out / f"{f:04d}.exr").st_mtime_ns for f in FRAMES}
    again = run(tmp, *command[1:])
    assert again.returncode == 0, again.stderr[-3000:]
    assert "all 4 frames already done" in again.stdout
    assert {f: os.stat(out / f"{f:04d}.exr").st_mtime_ns for f in FRAMES} == times


def test_an_unreachable_scheduler_fails_within_seconds(animation):
    tmp, blend, _ = animation
    start = time.monotonic()
    done = run(tmp, "farm", "render", str(blend), "--out", str(tmp / "none" / "####.exr"),
               "--scheduler", "tcp://127.0.0.1:9")  # fmt: skip
    elapsed = time.monotonic() - start
    assert done.returncode == 1
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert elapsed < 25.0, f"{elapsed:.1f} s (Dask's own connect timeout is 30 s)"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--out", "renders/frame.exr"], "has no '#' for the frame number"),
        (["--out", "r/####.exr", "--frames", "3-9"], "frame 5 lies outside the scene's frames 1-4"),
    ],
)
def test_bad_input_is_one_clear_line(animation, args, message):
    tmp, blend, _ = animation
    done = run(tmp, "farm", "render", str(blend), *args)
    assert done.returncode == 2, done.stderr
    assert message in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_farm_check_over_a_folder_prints_what_the_one_machine_checks_print(animation):
    """Two scenes (the animation at frames 1 and 4), references from the one-machine check,
    frame 4's replaced by frame 1's: the farm's report is the one-machine report, line for
    line, and fails as it does."""
    tmp, blend, _ = animation
    scenes, refs = tmp / "scenes", tmp / "refs"
    scenes.mkdir()
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    bpy.context.scene.frame_set(1)
    bpy.ops.wm.save_as_mainfile(filepath=str(scenes / "a.blend"), copy=True)
    bpy.context.scene.frame_set(4)
    bpy.ops.wm.save_as_mainfile(filepath=str(scenes / "b.blend"), copy=True)
    checks = [["check", str(scenes / f"{s}.blend"), "--reference", str(refs / f"{s}.exr")]
              for s in "ab"]  # fmt: skip
    script = (
        "import io, shutil, sys; from contextlib import redirect_stderr, redirect_stdout\n"
        "import addon; addon.register()\n"
        "from addon import cli\n"
        f"checks = {checks!r}\n"
        "for call in checks: assert cli.run(call + ['--update']) == 0\n"
        f"shutil.copy({str(refs / 'a.exr')!r}, {str(refs / 'b.exr')!r})\n"
        "out, err = io.StringIO(), io.StringIO()\n"
        "with redirect_stdout(out), redirect_stderr(err):\n"
        "    status = [cli.run(call) for call in checks]\n"
        "print('STATUS', status); print(out.getvalue() + 'STDERR\\n' + err.getvalue(), end='')\n"
    )
    env = dict(os.environ, HOME=str(tmp / "home"), PYTHONPATH=ROOT)
    one = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=240, env=env)  # fmt: skip
    assert one.returncode == 0, one.stderr[-2000:]
    passed, failed = one.stdout.split("STATUS [0, 1]\n", 1)[1].split("STDERR\n")
    assert "a.blend: matches the reference" in passed and "b.blend: " in failed
    farm = run(tmp, "farm", "check", str(scenes), "--references", str(refs), "--workers", "2")
    assert farm.returncode == 1, farm.stderr[-3000:]

    def report(text):
        return "".join(
            f"{line}\n" for line in text.splitlines() if line.startswith("fast_lerp check")
        )

    assert (report(farm.stdout), report(farm.stderr)) == (passed, failed)


def test_ctrl_c_cancels_and_leaves_only_complete_frames(animation):
    tmp, blend, _ = animation
    out = tmp / "interrupted"
    farm = start_farm(farm_command(tmp, blend, out, 1500), tmp, stderr=subprocess.DEVNULL)
    lines = []
    try:
        for line in farm.stdout:
            lines.append(line)
            if ": done (pid" in line:
                farm.send_signal(signal.SIGINT)
                break
        start = time.monotonic()
        lines += farm.stdout.readlines()
        farm.wait(timeout=60)
    finally:
        if farm.poll() is None:
            farm.kill()
    log = "".join(lines)
    assert farm.returncode == 1, log
    assert time.monotonic() - start < 60
    assert "cancelled: only complete frames were written" in log
    written = sorted(os.listdir(out)) if out.exists() else []
    assert len(written) < len(FRAMES), written
    assert all(name.endswith(".exr") and not name.startswith(".") for name in written), written
    assert all(read_exr(out / name).max() > 0 for name in written)


TIMING = ("seconds", "speedup", "extrapolated", "minutes")  # keys of the timing columns


def flatten(report, path="") -> dict:
    """{dotted path: leaf} of a JSON report, without the TIMING keys."""
    if isinstance(report, dict):
        items = [(k, v) for k, v in report.items() if not any(t in k for t in TIMING)]
    elif isinstance(report, list):
        items = list(enumerate(report))
    else:
        return {path: report}
    out = {}
    for key, value in items:
        out.update(flatten(value, f"{path}.{key}"))
    return out


def assert_same_report(farm: dict, one: dict) -> None:
    """The reports have the same keys and values apart from the timing columns; numbers to
    1e-5 relative (a scene's smooth normals may differ in the last bit between two processes
    that open it, Blender computes them in parallel: 1.3e-6 measured on a calibration
    error), the rest exactly."""
    farm, one = flatten(farm), flatten(one)
    assert sorted(farm) == sorted(one)
    for key, value in one.items():
        if isinstance(value, float):
            assert farm[key] == pytest.approx(value, rel=1e-5, abs=1e-12), key
        else:
            assert farm[key] == value, key


def test_farm_compare_of_a_list_reports_what_one_machine_compares_report(animation):
    """Two scenes (the animation at frames 1 and 4) compared on one machine and by ``farm
    compare`` on two workers: each report.json and each printed summary is the one-machine
    one, apart from the timing columns (seconds and speed-ups)."""
    tmp, blend, _ = animation
    scenes = tmp / "compare_scenes"
    scenes.mkdir()
    for frame, name in ((1, "a"), (4, "b")):
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        bpy.context.scene.frame_set(frame)
        bpy.ops.wm.save_as_mainfile(filepath=str(scenes / f"{name}.blend"), copy=True)
    options = ["--samples", "4,8", "--reference-samples", "16", "--cycles-seeds", "2",
               "--no-kernel-ggx"]  # fmt: skip
    calls = [["compare", str(scenes / f"{s}.blend"), "--out", str(tmp / "one" / s), *options]
             for s in "ab"]  # fmt: skip
    script = (
        "import addon; addon.register()\n"
        "from addon import cli\n"
        f"for call in {calls!r}: assert cli.run(call) == 0\n"
    )
    env = dict(os.environ, HOME=str(tmp / "home"), PYTHONPATH=ROOT)
    one = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=240, env=env)  # fmt: skip
    assert one.returncode == 0, one.stderr[-2000:]
    farm = run(tmp, "farm", "compare", str(scenes / "a.blend"), str(scenes / "b.blend"),
               "--out", str(tmp / "farm"), "--workers", "2", f"--args={' '.join(options)}")  # fmt: skip
    assert farm.returncode == 0, farm.stderr[-3000:]
    assert "2 workers" in farm.stdout

    def summaries(text):
        """The relative errors printed, the speed-ups cut off."""
        lines = [line for line in text.splitlines()
                 if re.match(r"fast_lerp compare: .*relative error", line)]  # fmt: skip
        return [re.sub(r"(, speed-up |, [\d.]+x / ).*$", "", line) for line in lines]

    assert summaries(farm.stdout) == summaries(one.stdout)
    assert len(summaries(one.stdout)) == 6  # the image and two materials, for each scene
    for s in "ab":
        with (
            open(tmp / "farm" / s / "report.json") as f,
            open(tmp / "one" / s / "report.json") as g,
        ):
            farm_report, one_report = json.load(f), json.load(g)
        assert_same_report(farm_report, one_report)
        assert farm_report["image"]["relative_error"] == one_report["image"]["relative_error"]


def test_a_scene_missing_on_a_worker_is_one_clear_line(animation):
    """A scheduler and a worker started as README's cluster commands start them, the worker in
    another folder; the scene is named /proc/self/cwd/anim.blend, a file in each process's own
    working folder: the client (in the scene's folder) sees it, the worker does not. ``farm
    render`` and ``farm check`` stop with one line naming the scene and the worker."""
    tmp, blend, _ = animation
    preload = os.path.join(ROOT, "addon", "farm", "fast_lerp_farm_worker.py")
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    elsewhere, address_file = tmp / "elsewhere", tmp / "scheduler.json"
    elsewhere.mkdir()
    common = ["--scheduler-file", str(address_file), "--preload", preload]
    env = dict(os.environ, HOME=str(tmp / "home"))
    scheduler = subprocess.Popen([dask, "scheduler", "--port", "0", "--dashboard-address", ":0",
                                  *common], cwd=elsewhere, env=env, stderr=subprocess.DEVNULL)  # fmt: skip
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not address_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        worker = subprocess.Popen([dask, "worker", "--nworkers", "1", "--nthreads", "1", *common],
                                  cwd=elsewhere, env=env, stderr=subprocess.DEVNULL)  # fmt: skip
        import distributed

        with distributed.Client(scheduler_file=str(address_file), timeout="60s") as client:
            client.wait_for_workers(1, timeout=60)
        with open(address_file) as f:
            address = json.load(f)["address"]
        scene = f"/proc/self/cwd/{blend.name}"
        for args in (["render", scene, "--out", str(tmp / "missing" / "####.exr")],
                     ["check", scene, "--references", str(tmp / "missing_refs")]):  # fmt: skip
            done = run(tmp, "farm", *args, "--scheduler", address, cwd=blend.parent)
            assert done.returncode == 1, done.stderr[-3000:]
            assert re.fullmatch(
                rf"fast_lerp farm: scene {scene} is missing on worker tcp://\S+: put it on "
                r"storage every worker sees at the same path\n",
                done.stderr,
            ), done.stderr
        assert not (tmp / "missing").exists()
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.terminate()
                process.wait(timeout=30)


def calibrate(tmp, name: str, *farm) -> tuple[dict, list[str], str]:
    """A tiny bench/calibrate.py run: (its results, its printed table, its log)."""
    path = tmp / f"{name}.json"
    command = [sys.executable, "-m", "bench.calibrate", "--size", "8", "--samples", "16",
               "--cycles-samples", "8", "--knots", "0,0.5,1", "--setups", "small point light",
               "--json", str(path), *farm]  # fmt: skip
    env = dict(os.environ, HOME=str(tmp / "home"), PYTHONPATH=ROOT)
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, env=env, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    with open(path) as f:
        results = json.load(f)
    table = done.stdout.split("per set-up\n", 1)[1].split("\n\n", 1)[0].splitlines()
    return results, table, done.stdout + done.stderr


def test_calibration_on_two_workers_equals_the_one_process_calibration(tmp_path):
    """bench/calibrate.py with --workers 2 renders its set-ups as farm tasks (chunks of each
    set-up's renders, each in a fresh scene of a worker's Blender process); the fit, the
    verification, the table printed and the results file are the one-process run's, apart
    from the minutes."""
    one, one_table, _ = calibrate(tmp_path, "one")
    farm, farm_table, log = calibrate(tmp_path, "farm", "--workers", "2")
    assert "2 workers" in log and re.search(r"\d+ render tasks on the farm", log), log
    assert farm_table == one_table and len(one_table) == 4, (farm_table, one_table)
    assert_same_report(farm, one)
    assert [e.get("terms") for e in farm["knots"]] == [e.get("terms") for e in one["knots"]]
