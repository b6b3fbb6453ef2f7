#!/usr/bin/env python3
"""Checks that two study CSVs are equal, row for row and cell for cell, in every column but
wall_seconds (the only one that depends on the machine's load).

    python3 scripts/same_csv.py A.csv B.csv "what A is"
"""
import csv, sys

a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:3])
assert len(a) == len(b), (len(a), len(b))
cols = [c for c in a[0] if c != "wall_seconds"]
bad = [(i, c) for i, (x, y) in enumerate(zip(a, b)) for c in cols if x[c] != y[c]]
assert not bad, f"{len(bad)} cells differ, first: {bad[:5]}"
print(f"{sys.argv[3]}: {len(a)} rows x {len(cols)} columns equal (wall_seconds aside)")
