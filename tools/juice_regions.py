#!/usr/bin/env python3
"""Region means of the juice renders against the transient_bdpt reference (docs/convergence.md,
issue 9.4). Usage: juice_regions.py DIR, DIR holding the renders (ptpb render -o): mask (the
haze off), juice_ref1, juice_ref2 (BDPT, seeds 1 and 2), ppb_R<R> and ppb2_R<R> (beams at fixed
R, seeds 1 and 2) for R in 0.00125 0.0025 0.005 0.01 0.02 (metres)."""
import json, sys, os
import numpy as np
D = sys.argv[1] if len(sys.argv) > 1 else '.'
mask = np.load(f'{D}/mask/transient.npy').sum(axis=(2, 3)) > 0
rows = np.arange(60)[:, None] * np.ones((1, 80), int)
regions = {
    'juice (all)': mask,
    'juice body, rows 24-45': mask & (rows >= 24) & (rows <= 45),
    'stream and surface, rows < 24': mask & (rows < 24),
    'mirror image, rows >= 46': mask & (rows >= 46),
    'haze and the rest': ~mask,
}
def steady(path):
    a = np.load(path)
    return a.sum(axis=3), a.sum(axis=(2, 3))  # (H, W, T), (H, W)
runs = {}
refs = [f'{D}/juice_ref{k}/transient.npy' for k in (1, 2) if os.path.exists(f'{D}/juice_ref{k}/transient.npy')]
runs['bdpt'] = [steady(p) for p in refs]
for R in ['0.00125', '0.0025', '0.005', '0.01', '0.02']:
    ps = [f'{D}/{pre}_R{R}/transient.npy' for pre in ('ppb', 'ppb2')]
    runs[R] = [steady(p) for p in ps if os.path.exists(p)]
# outliers: pixels whose steady value in some render exceeds 30x the median of that render
# over the pixel's region (1D beams' 1/sin fireflies and BDPT fireflies)
bad = np.zeros((60, 80), bool)
for k, rs in runs.items():
    for _, s in rs:
        for name, m in regions.items():
            med = np.median(s[m])
            bad |= m & (s > 30 * med)
print(f'outlier pixels left out: {bad.sum()} of 4800 ({(bad & mask).sum()} in the juice mask)')
def stats(rs, m):
    v = [s[m & ~bad].mean() for _, s in rs]
    mean = np.mean(v)
    se = np.std(v, ddof=1) / np.sqrt(len(v)) if len(v) > 1 else float('nan')
    return mean, se, v
ref = {name: stats(runs['bdpt'], m) for name, m in regions.items()}
print('| region | pixels | transient_bdpt | ' + ' | '.join(f'R = {float(R)*1000:g} mm' for R in runs if R != 'bdpt') + ' |')
print('|---|---|---|' + '---|' * (len(runs) - 1))
for name, m in regions.items():
    rm, rse, rv = ref[name]
    cells = []
    for R, rs in runs.items():
        if R == 'bdpt' or not rs:
            continue
        pm, pse, pv = stats(rs, m)
        ratio = pm / rm
        err = ratio * np.sqrt((pse / pm) ** 2 + (rse / rm) ** 2) if len(rs) > 1 and len(rv) > 1 else float('nan')
        cells.append(f'{ratio:.3f} ± {err:.3f}')
    print(f'| {name} | {(m & ~bad).sum()} | {rm:.4g} ± {rse:.2g} | ' + ' | '.join(cells) + ' |')
# the juice's time profile: early (the caustic front) and late (the glow) halves
for name, m in [('juice body, rows 24-45', regions['juice body, rows 24-45'])]:
    mm = m & ~bad
    tr = np.mean([t[mm].sum(axis=0) for t, _ in runs['bdpt']], axis=0)
    split = int(np.argmax(np.cumsum(tr) >= 0.5 * tr.sum()))
    print(f'{name}: half of the reference energy by bin {split} ({1.8 + 0.05 * split:.2f} ns)')
    for R, rs in runs.items():
        if R == 'bdpt' or not rs:
            continue
        tp = np.mean([t[mm].sum(axis=0) for t, _ in rs], axis=0)
        print(f'  R {R}: early {tp[:split].sum() / tr[:split].sum():.3f}, late {tp[split:].sum() / tr[split:].sum():.3f}')
