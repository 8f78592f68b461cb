"""Tests of the Python module ptpb (python/ptpbmodule.c), run by ctest as test_python:
PYTHONPATH=build/python python3 -m pytest tests/python. Tiny scenes (8 x 8 pixels, a few
bins and samples) so the whole file takes seconds."""
import gc
import json
import os
import resource
import signal
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import ptpb

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "scenes" / "tiny_plane.json"
FOG = ROOT / "scenes" / "cornell_fog.json"
CLI = os.environ.get("PTPB_CLI", str(ROOT / "build" / "ptpb"))

# (scene, overrides as --set strings): the reference path tracer and the paper's method
CASES = {
    "path_tracer": (TINY, ["camera.resolution=[8,8]", "renderer.spp=8"]),
    "photon_beams": (FOG, ["camera.resolution=[8,8]", "integrator.iterations=2",
                           "integrator.photons_per_iteration=2000", "transient.bins=6"]),
}


def cli_render(scene, sets, out, seed, threads):
    cmd = [CLI, "render", str(scene), "-o", str(out), "-q", "--no-progress",
           "--seed", str(seed), "--threads", str(threads)]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True)


# ------------------------------------------------------------------------------------
# Same numbers as the CLI

@pytest.mark.parametrize("case", sorted(CASES))
def test_identical_to_cli(case, tmp_path):
    scene, sets = CASES[case]
    cli_render(scene, sets, tmp_path / "cli", seed=7, threads=2)
    r = ptpb.render(str(scene), seed=7, threads=2, set=sets)
    cube = np.load(tmp_path / "cli" / "transient.npy")
    assert r.transient.dtype == np.float32 and r.transient.shape == cube.shape
    assert r.transient.tobytes() == cube.tobytes()
    r.save(tmp_path / "py")
    assert (tmp_path / "py" / "transient.npy").read_bytes() == (tmp_path / "cli" / "transient.npy").read_bytes()
    meta = json.loads((tmp_path / "cli" / "meta.json").read_text())
    h, w, t, _ = cube.shape
    assert r.steady.shape == (h, w, 3)
    assert r.times.shape == (t,)
    tm = meta["time"]
    assert np.allclose(r.times, tm["t_min_ns"] + (np.arange(t) + 0.5) * tm["bin_width_ns"])
    assert r.meta["shape"] == meta["shape"] and r.meta["seed"] == meta["seed"] == 7
    assert r.meta["settings"] == meta["settings"]


def test_scene_as_dict_string_and_path_agree():
    scene = json.loads(TINY.read_text())
    a = ptpb.render(TINY, seed=3, threads=1)
    b = ptpb.render(scene, seed=3, threads=2)
    c = ptpb.render(json.dumps(scene), seed=3, threads=1)
    assert a.transient.tobytes() == b.transient.tobytes() == c.transient.tobytes()


def test_set_dict_equals_set_list():
    a = ptpb.render(TINY, set={"camera.resolution": [4, 4], "renderer.spp": 2})
    b = ptpb.render(TINY, set=["camera.resolution=[4,4]", "renderer.spp=2"])
    assert a.transient.shape == (4, 4, 12, 3)
    assert a.transient.tobytes() == b.transient.tobytes()


# ------------------------------------------------------------------------------------
# Errors

def test_bad_value_names_json_path_and_value():
    with pytest.raises(ptpb.SceneError) as e:
        ptpb.render(TINY, set={"camera.fov": "wide"})
    assert isinstance(e.value, ValueError)
    msg = str(e.value)
    assert "camera.fov" in msg and "wide" in msg and "tiny_plane.json" in msg


def test_bad_value_in_dict_scene():
    scene = json.loads(TINY.read_text())
    scene["transient"]["bins"] = -2
    with pytest.raises(ptpb.SceneError, match=r"transient\.bins.*-2"):
        ptpb.render(scene)


def test_syntax_error_and_missing_file():
    with pytest.raises(ptpb.SceneError, match="syntax error"):
        ptpb.render('{"camera": ')
    with pytest.raises(OSError, match="no_such_scene.json"):
        ptpb.render("no_such_scene.json")
    with pytest.raises(ValueError, match="key.path=value"):
        ptpb.render(TINY, set=["no_equals_sign"])


def test_mesh_outside_needs_allow_outside(tmp_path):
    mesh = tmp_path / "tri.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = json.loads(TINY.read_text())
    scene["primitives"].append({"type": "mesh", "file": str(mesh)})
    with pytest.raises(ptpb.SceneError, match=r"primitives\[2\]\.file.*absolute path.*--allow-outside"):
        ptpb.render(scene, set={"renderer.spp": 1})
    r = ptpb.render(scene, set={"renderer.spp": 1}, allow_outside=True)
    assert r.transient.shape == (6, 8, 12, 3)


def test_unknown_key_warns():
    with pytest.warns(UserWarning, match="bogus"):
        ptpb.render(TINY, set={"renderer.bogus": 1, "camera.resolution": [2, 2]})


# ------------------------------------------------------------------------------------
# Progress, GIL, interrupt

def test_progress_calls_photon_beams():
    calls = []
    _, sets = CASES["photon_beams"]
    ptpb.render(FOG, set=sets + ["integrator.iterations=3"], progress=lambda d, t: calls.append((d, t)))
    assert 1 <= len(calls) <= 3 and calls[-1] == (3, 3)
    assert [d for d, _ in calls] == sorted({d for d, _ in calls})


def test_progress_calls():
    calls = []
    r = ptpb.render(TINY, set={"renderer.spp": 16}, progress=lambda d, t: calls.append((d, t)))
    assert 1 <= len(calls) <= 100
    dones = [d for d, _ in calls]
    assert dones == sorted(dones)
    total = 8 * 6 * 16  # samples: pixels x spp
    assert all(t == total for _, t in calls)
    assert calls[-1] == (total, total) and calls.count((total, total)) == 1
    assert not r.interrupted


def test_progress_exception_stops_render():
    seen = []

    def boom(done, total):
        seen.append(done)
        raise RuntimeError("stop here")

    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="stop here") as e:
        ptpb.render(TINY, set={"renderer.spp": 1 << 22, "camera.resolution": [8, 8]}, threads=2, progress=boom)
    assert len(seen) == 1  # not called again after it raised
    assert time.monotonic() - t0 < 20
    assert e.value.result.interrupted
    assert e.value.result.transient.shape == (8, 8, 12, 3)


def test_gil_released_while_rendering():
    ticks = [0]
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    th = threading.Thread(target=tick)
    th.start()
    try:
        before = ticks[0]
        ptpb.render(TINY, set={"renderer.spp": 2048}, threads=1)
        during = ticks[0] - before
    finally:
        done.set()
        th.join()
    assert during > 5


def test_sigint_raises_keyboard_interrupt_with_partial_result():
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            ptpb.render(TINY, set={"renderer.spp": 1 << 24, "camera.resolution": [8, 8]}, threads=2)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 20
    r = e.value.result
    assert r.interrupted and r.meta["interrupted"] is True
    assert r.transient.shape == (8, 8, 12, 3) and np.isfinite(r.transient).all()
    assert r.transient.sum() > 0  # something was rendered before the stop
    # Python's own handler is back: a later render runs normally
    assert not ptpb.render(TINY).interrupted


def test_sigint_runs_pythons_own_handler():
    got = []
    old = signal.signal(signal.SIGINT, lambda sig, frame: got.append(sig))
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        r = ptpb.render(TINY, set={"renderer.spp": 1 << 24, "camera.resolution": [8, 8]}, threads=2)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, old)
    assert got == [signal.SIGINT] and r.interrupted  # the handler did not raise: a result


def test_render_from_another_thread():
    out = []
    th = threading.Thread(target=lambda: out.append(ptpb.render(TINY, seed=2)))
    th.start()
    th.join()
    assert out[0].transient.tobytes() == ptpb.render(TINY, seed=2).transient.tobytes()


# ------------------------------------------------------------------------------------
# load

def test_save_load_round_trip(tmp_path):
    r = ptpb.render(TINY, seed=5)
    r.save(tmp_path / "out")
    for name in ("transient.npy", "steady.exr", "steady.png", "meta.json"):
        assert (tmp_path / "out" / name).is_file()
    assert len(list((tmp_path / "out" / "frames").glob("frame_*.png"))) == 12
    back = ptpb.load(tmp_path / "out")
    assert back.transient.tobytes() == r.transient.tobytes()
    assert np.array_equal(back.times, r.times)
    assert back.meta == r.meta
    assert np.array_equal(back.steady, r.steady.astype(np.float32))  # steady.exr holds float32
    assert not back.interrupted


def test_save_respects_the_output_lock(tmp_path):
    """save() takes the output directory's lock, as ptpb render does (issue 14 row 7)."""
    import fcntl
    r = ptpb.render(TINY, seed=5)
    out = tmp_path / "busy"
    out.mkdir()
    with open(out / ".ptpb.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a render is writing here
        with pytest.raises(OSError, match="another render"):
            r.save(out)
        assert not (out / "meta.json").exists()
    os.unlink(out / ".ptpb.lock")
    (out / ".meta.json.tmp-AbCdEfGhIjKl").write_text("stale")
    r.save(out)
    assert (out / "meta.json").is_file()
    assert not list(out.glob("*.tmp-*")) and not list(out.glob(".*.tmp-*"))
    assert not (out / ".ptpb.lock").exists()


def test_load_refuses_disagreeing_meta(tmp_path):
    ptpb.render(TINY).save(tmp_path)
    meta_path = tmp_path / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["time"]["bins"] = 11
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="meta.json"):
        ptpb.load(tmp_path)
    meta["time"]["bins"] = 12
    meta["shape"] = [6, 8, 11, 3]
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="shape"):
        ptpb.load(tmp_path)
    meta["shape"] = [6, 8, 12, 3]
    meta["time"]["t_max_ns"] = 31
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="time axis"):
        ptpb.load(tmp_path)
    with pytest.raises(OSError):
        ptpb.load(tmp_path / "missing")


# ------------------------------------------------------------------------------------
# Reference counts and memory

def rss_kib():
    """The resident set size now (not the peak), KiB."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * (resource.getpagesize() // 1024)


def test_no_leak_over_100_renders(tmp_path):
    """100 x (render, save, load): no reference kept, Python and C memory bounded."""
    scene = json.loads(TINY.read_text())
    # a film of 32 x 32 x 24 x 3 floats (288 KiB): one leaked per render would show in RSS
    sets = {"camera.resolution": [32, 32], "renderer.spp": 1, "transient.bins": 24}

    def progress(done, total):
        pass

    out = str(tmp_path / "out")

    def once():
        r = ptpb.render(scene, set=sets, progress=progress, seed=1)
        r.save(out, frames_every=0)
        back = ptpb.load(out)
        return r.transient.sum() + r.steady.sum() + len(r.meta) + r.times.size + back.transient.size

    for _ in range(5):
        once()
    gc.collect()
    refs = (sys.getrefcount(scene), sys.getrefcount(sets), sys.getrefcount(progress), sys.getrefcount(out))
    rss0 = rss_kib()
    tracemalloc.start()
    snap0 = tracemalloc.take_snapshot()
    for _ in range(100):
        once()
    gc.collect()
    grown = sum(s.size_diff for s in tracemalloc.take_snapshot().compare_to(snap0, "filename"))
    tracemalloc.stop()
    rss1 = rss_kib()
    assert (sys.getrefcount(scene), sys.getrefcount(sets), sys.getrefcount(progress), sys.getrefcount(out)) == refs
    assert grown < 64 * 1024, f"Python memory grew by {grown} bytes over 100 renders"
    assert rss1 - rss0 < 8 * 1024, f"RSS grew by {rss1 - rss0} KiB over 100 renders"
