#!/usr/bin/env bash
# test_nlos_sensor.sh PTPB - `ptpb sensor` (the SPAD model) on a small nlos capture:
# the expected counts are pulses x efficiency x etendue x 1e-9 / (h c / lambda) x the mean
# over RGB of each bin, plus (dark + ambient) x bin width x pulses; Poisson counts agree
# with them (total within 5 sigma, mean chi^2 near 1); a Gaussian jitter keeps the total
# and the mean time and adds its variance; an IRF from a CSV delays by its mean; a dead
# time longer than the window gives at most one count per pulse with the first-photon
# (pile-up) distribution; seeds repeat; counts.hdf5 is tal's layout with H = the counts;
# bad options exit 2.
. "$(dirname "$0")/lib.sh" test_nlos_sensor "$@"

cat > "$tmp/scene.json" <<'JSON'
{"bsdfs": [{"name": "wall", "type": "lambert", "albedo": 0.7}, {"name": "patch", "type": "lambert", "albedo": 0.9}],
 "primitives": [
  {"name": "wall", "type": "quad", "bsdf": "wall", "transform": {"scale": [3, 1, 3], "rotation": [90, 0, 0]}},
  {"name": "patch", "type": "quad", "bsdf": "patch",
   "transform": {"scale": [0.3, 1, 0.3], "rotation": [-90, 0, 0], "position": [0.1, 0.05, 0.8]}}],
 "camera": {"type": "nlos", "scan": "confocal",
            "grid": {"center": [0, 0, 0], "u": [1, 0, 0], "v": [0, 1, 0], "size": [1.0, 1.0], "resolution": [4, 3]},
            "laser_origin": [0, 1.5, 2], "sensor_origin": [0, 1.5, 2]},
 "integrator": {"type": "transient_path_tracer", "max_bounces": 2},
 "renderer": {"spp": 1024}, "transient": {"t_min": 2, "t_max": 12, "bins": 80}}
JSON
run render "$tmp/scene.json" -o "$tmp/cap" --no-progress --quiet --threads 2
[ "$rc" = 0 ] && ok || fail "render: $err"

sensor() { run sensor "$tmp/cap" "$@"; [ "$rc" = 0 ] && ok || fail "ptpb sensor $*: $err"; }
sensor --pulses 200000 -o "$tmp/plain"
sensor --pulses 200000 -o "$tmp/plain2"
sensor --pulses 200000 --seed 7 -o "$tmp/seed7"
sensor --pulses 200000 --jitter-fwhm 400 -o "$tmp/jitter"
printf 't_ps,weight\n# a delay of 250 ps\n-125,0\n0,0\n250,1\n500,0\n' >"$tmp/irf.csv"
sensor --pulses 200000 --irf "$tmp/irf.csv" -o "$tmp/irf"
sensor --pulses 1000 --etendue 1e-30 --dark-rate 2e6 --ambient-rate 3e6 -o "$tmp/dark"
sensor --pulses 20000 --etendue 2e-6 --dead-time 20 -o "$tmp/dead"

$py - "$tmp" <<'PY' && ok || fail "sensor model checks"
import json, sys
import numpy as np
d = sys.argv[1]
cube = np.load(d + "/cap/transient.npy")            # (H, W, T, 3)
S = cube.mean(axis=3).astype(np.float64)            # mean over RGB
dt = 10.0 / 80
h, c = 6.62607015e-34, 299792458.0
K = 0.3 * 1e-6 * 1e-9 * 532e-9 / (h * c)
def load(name):
    return np.load(d + "/" + name + ".npy").astype(np.float64), np.load(d + "/" + name + "_expected.npy").astype(np.float64)
cnt, exp = load("plain")
assert cnt.shape == (3, 4, 80), cnt.shape
assert np.allclose(exp, 200000 * K * S, rtol=1e-5, atol=1e-6), "expected counts"
assert np.all(cnt == np.floor(cnt)) and cnt.min() >= 0
tot, etot = cnt.sum(), exp.sum()
print("poisson: counts %.0f, expected %.1f" % (tot, etot))
assert abs(tot - etot) < 5 * np.sqrt(etot)
m = exp > 5
chi2 = ((cnt[m] - exp[m]) ** 2 / exp[m]).mean()
print("poisson: mean chi^2 %.3f over %d bins" % (chi2, m.sum()))
assert abs(chi2 - 1) < 5 * np.sqrt(2.0 / m.sum())
assert np.array_equal(cnt, load("plain2")[0]), "same seed, same counts"
assert not np.array_equal(cnt, load("seed7")[0]), "another seed, other counts"
# Gaussian jitter: total and mean time kept, variance + sigma^2 (+ the bins' 1/12)
_, ej = load("jitter")
t = (np.arange(80) + 0.5) * dt
def moments(e):
    w = e.sum(axis=(0, 1))
    mu = (w * t).sum() / w.sum()
    return w.sum(), mu, (w * (t - mu) ** 2).sum() / w.sum()
n0, mu0, v0 = moments(exp)
n1, mu1, v1 = moments(ej)
sigma = 0.4 / (2 * np.sqrt(2 * np.log(2)))
print("jitter: mean %.4f -> %.4f ns, variance %.5f -> %.5f (+%.5f expected)" % (mu0, mu1, v0, v1, sigma**2 + dt**2 / 12))
assert abs(n1 / n0 - 1) < 1e-4 and abs(mu1 - mu0) < 1e-3
assert abs((v1 - v0) / (sigma**2 + dt**2 / 12) - 1) < 0.03
# the IRF: a triangle from 0 to 500 ps peaking at 250: mean delay 250 ps
_, ei = load("irf")
n2, mu2, _ = moments(ei)
print("irf: mean %.4f -> %.4f ns" % (mu0, mu2))
assert abs(n2 / n0 - 1) < 1e-4 and abs((mu2 - mu0) - 0.25) < 0.1 * dt
# dark counts and ambient light: (2e6 + 3e6) /s x bin x pulses in every bin
cd, ed = load("dark")
lam = 5e6 * dt * 1e-9 * 1000
assert np.allclose(ed, lam, rtol=1e-6), (ed.mean(), lam)
assert abs(cd.mean() - lam) < 5 * np.sqrt(lam / cd.size)
# dead time (20 ns > the window): one detection per pulse at most, first-photon statistics
ct, et = load("dead")
assert ct.sum(axis=2).max() <= 20000
lam = et / 20000                                    # per pulse
first = (1 - np.exp(-lam)) * np.exp(-(np.cumsum(lam, axis=2) - lam))
want = 20000 * first
print("dead time: %.0f counts (no dead time %.0f, first-photon model %.1f)" % (ct.sum(), et.sum(), want.sum()))
assert et.sum() > 1.2 * ct.sum()                    # pile-up loses counts
for p in [(1, 1), (2, 2), (0, 3)]:
    c1, w1 = ct[p].sum(), want[p].sum()
    assert abs(c1 - w1) < 5 * np.sqrt(w1) + 1, (p, c1, w1)
    m = want[p] > 20
    chi2 = ((ct[p][m] - want[p][m]) ** 2 / want[p][m]).mean()
    assert chi2 < 1 + 5 * np.sqrt(2.0 / max(m.sum(), 1)), (p, chi2)
PY

if [ -f "$tmp/cap/capture.hdf5" ]; then
  [ -f "$tmp/plain.hdf5" ] && ok || fail "no counts HDF5"
  $py - "$tmp" <<'PY' && ok || fail "counts.hdf5 checks"
import sys
import h5py, numpy as np, yaml
d = sys.argv[1]
f, g = h5py.File(d + "/plain.hdf5", "r"), h5py.File(d + "/cap/capture.hdf5", "r")
assert set(f.keys()) == set(g.keys()), (sorted(f.keys()), sorted(g.keys()))
cnt = np.load(d + "/plain.npy")
assert np.array_equal(f["H"][()], cnt.transpose(2, 1, 0)) and f["H"].dtype == np.float32
for k in g.keys():
    if k not in ("H", "scene_info"):
        assert np.array_equal(f[k][()], g[k][()]), k
info = yaml.load(f["scene_info"][()], Loader=yaml.Loader)
assert info["sensor"]["pulses"] == 200000 and info["scan"] == "confocal"
PY
else
  echo "test_nlos_sensor: SKIP the HDF5 checks: no capture.hdf5 (ptpb built without HDF5)"
fi

expect_rc 2 sensor "$tmp/cap" --efficiency 2
contains "--efficiency" "$err" "bad efficiency"
expect_rc 2 sensor "$tmp/cap" --pulses 0
expect_rc 2 sensor "$tmp/cap" --irf "$tmp/nothere.csv"
contains "nothere.csv" "$err" "missing IRF file"
printf '0,1\nx,y\n' >"$tmp/bad.csv"
expect_rc 2 sensor "$tmp/cap" --irf "$tmp/bad.csv"
contains "bad.csv:2" "$err" "bad IRF line"
expect_rc 2 sensor "$tmp/cap" --irf "$tmp/irf.csv" --jitter-fwhm 10
expect_rc 2 sensor "$tmp/nothere"
finish
