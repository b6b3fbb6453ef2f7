#!/usr/bin/env python3
"""Checks a `sphbench run --vtk` folder with the standard library only: every file named by
particles.pvd parses as VTK XML (base64 binary, UInt64 headers), its point count matches its
arrays, and the last fluid frame's velocity equals field.csv's last time, value for value.

    python3 scripts/check_vtk.py OUT_DIR
"""
import base64, csv, struct, sys, xml.etree.ElementTree as ET
from pathlib import Path


def arrays(path):
    root = ET.parse(path).getroot()
    assert root.get("type") == "UnstructuredGrid" and root.get("header_type") == "UInt64"
    piece = root.find("UnstructuredGrid/Piece")
    n = int(piece.get("NumberOfPoints"))
    out = {}
    for da in piece.iter("DataArray"):
        raw = base64.b64decode(da.text.strip())
        size = struct.unpack("<Q", raw[:8])[0]
        fmt = {"Float64": "d", "UInt8": "B", "UInt64": "Q", "Int64": "q"}[da.get("type")]
        vals = struct.unpack("<%d%s" % (size // struct.calcsize(fmt), fmt), raw[8 : 8 + size])
        out[da.get("Name")] = (int(da.get("NumberOfComponents", "1")), vals)
    return n, out


def main(d):
    d = Path(d)
    sets = ET.parse(d / "particles.pvd").getroot().findall("Collection/DataSet")
    assert sets, "particles.pvd names no data set"
    last = None
    for s in sets:
        n, a = arrays(d / s.get("file"))
        for name, (k, vals) in a.items():
            if name not in ("connectivity", "offsets", "types"):
                assert len(vals) == k * n, (s.get("file"), name, len(vals), n)
        if s.get("part") == "0":
            last = (float(s.get("timestep")), n, a)
    t, n, a = last
    rows = list(csv.DictReader(open(d / "field.csv")))
    t_csv = max(float(r["t"]) for r in rows)
    rows = [r for r in rows if float(r["t"]) == t_csv]
    assert abs(t - t_csv) <= 1e-12 * max(1.0, t), (t, t_csv)
    assert n == len(rows), ("points", n, "field.csv rows", len(rows))
    vel = a["velocity"][1]
    pts = a["Points"][1]
    for i, r in enumerate(rows):
        assert (pts[3 * i], pts[3 * i + 1]) == (float(r["x"]), float(r["y"])), i
        assert (vel[3 * i], vel[3 * i + 1]) == (float(r["u"]), float(r["v"])), i
    print(f"ok: {len(sets)} data sets; last fluid frame t = {t}: {n} points, velocity = field.csv")


if __name__ == "__main__":
    main(sys.argv[1])
