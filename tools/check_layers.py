#!/usr/bin/env python3
"""check_layers.py - the library's modules (folders of src/) depend downward only.

Every `#include "MODULE/..."` in src/MODULE2/* must name a module of a lower level than
MODULE2's (or MODULE2 itself); src/ never includes apps/ or tests/. Levels (docs/design.md):
  0 core
  1 geometry, media, materials, camera
  2 lights (area lights are shapes)
  3 film (the cube, its deposits and the file writers; emission profiles from lights)
  4 scene (reads the file into media, shapes, lights, camera, film settings)
  5 photons, output (light paths and beams; a render's output directory and meta.json)
  6 integrators (the methods, the render driver, the registry and the load entry points)
Prints each violation (file:line: include) and exits 1 if there is one.
usage: tools/check_layers.py [SOURCE_ROOT]"""
import os
import re
import sys

LEVELS = {"core": 0, "geometry": 1, "media": 1, "materials": 1, "camera": 1, "lights": 2,
          "film": 3, "scene": 4, "photons": 5, "output": 5, "integrators": 6}

def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    src = os.path.join(root, "src")
    bad = 0
    seen = set()
    for dirpath, _, files in os.walk(src):
        rel = os.path.relpath(dirpath, src).split(os.sep)
        mod = rel[0]
        if mod == ".":
            continue
        if mod not in LEVELS:
            print(f"src/{mod}: a module without a level (add it to tools/check_layers.py and docs/design.md)")
            bad += 1
            continue
        seen.add(mod)
        for f in sorted(files):
            if not f.endswith((".c", ".h", ".cpp")):
                continue
            path = os.path.join(dirpath, f)
            with open(path, errors="replace") as fh:
                for n, line in enumerate(fh, 1):
                    m = re.match(r'\s*#\s*include\s+"([^"/]+)/', line)
                    if not m:
                        continue
                    dep = m.group(1)
                    where = f"{os.path.relpath(path, root)}:{n}: {line.strip()}"
                    if dep not in LEVELS:
                        print(f"{where}: includes outside the library's modules")
                        bad += 1
                    elif dep != mod and LEVELS[dep] >= LEVELS[mod]:
                        print(f"{where}: {mod} (level {LEVELS[mod]}) must not depend on {dep} (level {LEVELS[dep]})")
                        bad += 1
    if not seen:
        print(f"{src}: no modules found")
        return 1
    print(f"check_layers: {len(seen)} modules, {bad} upward or outside includes")
    return 1 if bad else 0

if __name__ == "__main__":
    sys.exit(main())
