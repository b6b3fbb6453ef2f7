#!/usr/bin/env python3
"""An independent check of `sphbench score` on taylor-green: the particle L2 error of a field
CSV (t,x,y,u,v, as export_field.py writes it) against the exact Taylor-Green solution,
computed here from the formula alone, beside the field_l2 of a summary.json.

    python3 scripts/peers/check_taylor_green_l2.py field.csv out/score-taylor-green/summary.json [--re 100]

L2 = sqrt(mean |v - v_exact|^2) / (U e^{bt}), b = -8 pi^2 / Re, over the rows at the last t
(docs/physics.md §10). Exits 1 if the two differ by more than 1e-6.
"""
import argparse
import csv
import json
import math


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("field")
    ap.add_argument("summary")
    ap.add_argument("--re", type=float, default=100.0)
    a = ap.parse_args()
    with open(a.field) as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    t = rows[-1]["t"]
    rows = [r for r in rows if r["t"] == t]
    b = -8.0 * math.pi ** 2 / a.re
    e = math.exp(b * t)
    sq = 0.0
    for r in rows:
        ue = -e * math.cos(2 * math.pi * r["x"]) * math.sin(2 * math.pi * r["y"])
        ve = e * math.sin(2 * math.pi * r["x"]) * math.cos(2 * math.pi * r["y"])
        sq += (r["u"] - ue) ** 2 + (r["v"] - ve) ** 2
    l2 = math.sqrt(sq / len(rows)) / e
    with open(a.summary) as f:
        ours = json.load(f)["errors"]["field_l2"]
    print(f"t = {t}, {len(rows)} particles: L2 here {l2:.12e}, sphbench score {ours:.12e}, difference {abs(l2 - ours):.2e}")
    raise SystemExit(0 if abs(l2 - ours) <= 1e-6 else 1)


if __name__ == "__main__":
    main()
