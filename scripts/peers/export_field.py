#!/usr/bin/env python3
"""Writes one PySPH output's fluid particles as the field CSV that `sphbench score` reads:
t,x,y,u,v in the problem's units (x/L, u/U, t in its time unit), every value in Python's
shortest round-trip form, so any scorer reading the file sees the same numbers.

    $VENV/bin/python scripts/peers/export_field.py RUN_DIR [--at T | --last K] [--array fluid] \
        [--length L --speed U --time T0] > field.csv
    sphbench score --scene taylor-green --field field.csv

RUN_DIR is PySPH's output folder (`-d`); the output closest to time T is taken, or the last K
outputs (default: the last one; `sphbench score` averages a steady problem's times on the
centrelines). --length, --speed and --time are the problem's L, U and time unit in PySPH's
units (all 1 for PySPH's taylor_green, cavity, poiseuille and couette examples, which work
in units of L and U). Needs PySPH importable (the venv of scripts/peers/README.md).
"""
import argparse
import sys

from pysph.solver.utils import get_files, load


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--at", type=float, default=None, help="time of the output (default: last)")
    ap.add_argument("--last", type=int, default=1, help="the last K outputs")
    ap.add_argument("--array", default="fluid")
    ap.add_argument("--length", type=float, default=1.0)
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--time", type=float, default=1.0)
    a = ap.parse_args()
    files = get_files(a.run_dir)
    if not files:
        sys.exit(f"{a.run_dir}: no PySPH output files")
    if a.at is not None:
        chosen = [min(files, key=lambda f: abs(float(load(f)["solver_data"]["t"]) - a.at))]
    else:
        chosen = files[-max(a.last, 1):]
    out = sys.stdout
    out.write("t,x,y,u,v\n")
    for f in chosen:
        data = load(f)
        if a.array not in data["arrays"]:
            sys.exit(f"{f}: no particle array '{a.array}' (it has: {', '.join(data['arrays'])})")
        p = data["arrays"][a.array]
        t = float(data["solver_data"]["t"]) / a.time
        # Real particles only: periodic and parallel runs also hold ghost (tag 2) and
        # remote (tag 1) copies.
        real = [i for i, tag in enumerate(p.tag) if tag == 0] if "tag" in p.properties else range(len(p.x))
        for i in real:
            out.write(f"{t!r},{float(p.x[i]) / a.length!r},{float(p.y[i]) / a.length!r},"
                      f"{float(p.u[i]) / a.speed!r},{float(p.v[i]) / a.speed!r}\n")
        step = data["solver_data"].get("count", "")
        print(f"{f}: {len(real)} particles of '{a.array}' at t = {t!r}, step {step}", file=sys.stderr)


if __name__ == "__main__":
    main()
