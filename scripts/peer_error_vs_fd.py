#!/usr/bin/env python3
"""A peer's cavity error against sphbench's FD reference, by sphbench's own metric: RMS over
the interior reference points (wall end points excluded) of the centreline velocity, in
units of U. The peer's values at Ghia's points come from pysph_ghia_compare.py's
ghia_compare.json; the FD values at the same points from any `sphbench run` of the same
cavity (its centerline_u.csv / centerline_v.csv, column u_ref / v_ref).

    python3 scripts/peer_error_vs_fd.py PYSPH_OUT/ghia_compare.json SPHBENCH_RUN_DIR
"""
import csv, json, math, sys

peer = json.load(open(sys.argv[1]))
run = sys.argv[2]


def rms(coords, values, file, s, col):
    """Matched by coordinate (the peer lists Ghia's points in his order)."""
    ref = {round(float(r[s]), 4): float(r[col]) for r in csv.DictReader(open(f"{run}/{file}"))}
    d = [v - ref[round(c, 4)] for c, v in zip(coords, values) if 0.0 < c < 1.0]
    assert len(d) == len(ref) - 2, (file, len(d), len(ref))
    return math.sqrt(sum(x * x for x in d) / len(d))


u = rms(peer["y"], peer["u_pysph"], "centerline_u.csv", "y", "u_ref")
v = rms(peer["x"], peer["v_pysph"], "centerline_v.csv", "x", "v_ref")
print(json.dumps({"u_rms_fd": u, "v_rms_fd": v, "u_rms_ghia": peer["interior"]["u"]["rms"],
                  "v_rms_ghia": peer["interior"]["v"]["rms"]}))
