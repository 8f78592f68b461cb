#!/usr/bin/env python3
"""make_smoke.py - write a procedural smoke plume as a Mitsuba .vol density grid.

A column of smoke rising from a source near the floor: its axis sways with height, its
radius grows as it rises, its density falls off smoothly from the axis and towards the
top, and a sum of a few sinusoidal octaves (a cheap turbulence) breaks it into puffs and
curls. Values sit at the lattice vertices of the box (ptpb's grid media, trilinear
between them); the box spans [-W/2, W/2] x [0, H] x [-W/2, W/2] metres. Pure Python (no
numpy), deterministic.

usage: tools/make_smoke.py OUT.vol [--res NX NY NZ] [--width W] [--height H]
"""
import argparse
import math
import struct
import sys


def turbulence(x, y, z):
    """A few octaves of products of sines: values in about [-1, 1]."""
    t, amp, f = 0.0, 0.5, 3.0
    for k in range(4):
        t += amp * math.sin(f * x + 1.7 * k + 2.0 * math.sin(0.7 * f * y)) * math.cos(f * z - 0.9 * k + 1.3 * y)
        amp *= 0.5
        f *= 2.1
    return t


def density(x, y, z, width, height):
    """Smoke density at (x, y, z) (metres; y up)."""
    h = y / height  # 0 at the source, 1 at the top of the box
    if h <= 0.0 or h >= 1.0:
        return 0.0
    # the axis sways and the plume widens as it rises
    cx = 0.12 * width * math.sin(2.8 * h + 0.4) * h
    cz = 0.08 * width * math.sin(3.7 * h + 1.1) * h
    radius = width * (0.06 + 0.28 * h)
    r = math.hypot(x - cx, z - cz) / radius
    # curl the edge with turbulence; fade in above the source and out towards the top
    r *= 1.0 + 0.35 * turbulence(x / width * 2.0, h * 2.5, z / width * 2.0)
    if r >= 1.0:
        return 0.0
    core = (1.0 - r * r) ** 2
    fade = min(1.0, h / 0.06) * (1.0 - h) ** 1.5
    puffs = 0.6 + 0.4 * turbulence(x / width * 5.0 + 3.0, h * 6.0, z / width * 5.0 - 1.0)
    return max(0.0, 6.0 * core * fade * puffs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--res", type=int, nargs=3, default=[40, 56, 40], metavar=("NX", "NY", "NZ"))
    ap.add_argument("--width", type=float, default=0.8, help="box width and depth, metres")
    ap.add_argument("--height", type=float, default=1.1, help="box height, metres")
    a = ap.parse_args()
    nx, ny, nz = a.res
    if min(nx, ny, nz) < 2:
        sys.exit("make_smoke.py: --res needs at least 2 vertices per axis")
    w, hgt = a.width, a.height
    box = (-w / 2, 0.0, -w / 2, w / 2, hgt, w / 2)
    values = []
    for k in range(nz):
        z = box[2] + (box[5] - box[2]) * k / (nz - 1)
        for j in range(ny):
            y = box[1] + (box[4] - box[1]) * j / (ny - 1)
            for i in range(nx):
                x = box[0] + (box[3] - box[0]) * i / (nx - 1)
                values.append(density(x, y, z, w, hgt))
    with open(a.out, "wb") as f:
        f.write(b"VOL" + bytes([3]))
        f.write(struct.pack("<iiiii", 1, nx, ny, nz, 1))
        f.write(struct.pack("<6f", *box))
        f.write(struct.pack("<%df" % len(values), *values))
    print("%s: %d x %d x %d, box %s m, max density %.3g" % (a.out, nx, ny, nz, box, max(values)))


if __name__ == "__main__":
    main()
