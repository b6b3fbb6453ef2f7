#!/usr/bin/env python3
"""Runs PySPH 1.0b2's own examples, unmodified, at several resolutions, one core each, and
records for every run: the exact command, the date, the steps and PySPH's own solve time
("Run took", setup and code generation excluded). Outputs stay in --out (outside the
repository); scoring them with sphbench's metric is a later step (README.md here).

    python3 -m venv $VENV && $VENV/bin/pip install pysph==1.0b2
    $VENV/bin/python scripts/peers/run_pysph.py --out /tmp/peers [--only taylor-green] [--quick]

poiseuille and couette fix their resolution at module level (dx); the runner imports the
example and sets dx (and what the example derives from it at import) before it builds the
application, without touching the example's file.
"""
import argparse, datetime, json, os, re, subprocess, sys, time
from pathlib import Path

HERE = Path(__file__).resolve().parent

# (problem, scheme label, example module, extra options, resolutions)
RUNS = [
    ("taylor-green", "edac", "taylor_green", ["--scheme", "edac", "--tf", "2", "--re", "100"], [25, 50, 100]),
    ("taylor-green", "tvf", "taylor_green", ["--scheme", "tvf", "--tf", "2", "--re", "100"], [25, 50, 100]),
    ("taylor-green", "wcsph", "taylor_green", ["--scheme", "wcsph", "--tf", "2", "--re", "100"], [25, 50, 100]),
    ("taylor-green", "wcsph+kernel-correction=gradient", "taylor_green",
     ["--scheme", "wcsph", "--kernel-correction", "gradient", "--tf", "2", "--re", "100"], [25, 50, 100]),
    ("cavity-re100", "tvf", "cavity", ["--scheme", "tvf", "--tf", "10", "--re", "100"], [25, 50, 100]),
    ("cavity-re100", "edac", "cavity", ["--scheme", "edac", "--tf", "10", "--re", "100"], [25, 50, 100]),
    ("poiseuille", "tvf", "poiseuille", ["--tf", "20"], [20, 40, 80]),
    ("couette", "tvf", "couette", ["--tf", "20"], [20, 40, 80]),
]
QUICK = [("taylor-green", "edac", "taylor_green", ["--scheme", "edac", "--tf", "2", "--re", "100"], [20])]

# The examples whose resolution is a module constant: a driver sets it (and what the module
# derives from it at import: h0, the ghost extent, couette's dt) before the run.
DRIVER = r'''
import importlib, sys
import numpy as np
name, n = sys.argv[1], int(sys.argv[2])
m = importlib.import_module("pysph.examples." + name)
width = 1.0  # both channels are 2d = 1 wide
m.dx = width / n
m.ghost_extent = 5 * m.dx
m.h0 = m.hdx * m.dx
sys.argv = [name] + sys.argv[3:]
if name == "couette":
    m.dt_cfl = 0.25 * m.h0 / (m.c0 + m.Vmax)
    m.dt_viscous = 0.125 * m.h0 ** 2 / m.nu
    m.dt = min(m.dt_cfl, m.dt_viscous, m.dt_force)
    app = m.CouetteFlow()
else:
    app = m.PoiseuilleFlow()
app.run()
'''


def command(py, module, opts, nx, out):
    if module in ("poiseuille", "couette"):
        return [py, "-c", DRIVER, module, str(nx)] + opts + ["-d", str(out)]
    return [py, "-m", f"pysph.examples.{module}", "--nx", str(nx)] + opts + ["-d", str(out)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--only", default=None, help="one problem")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    root = Path(a.out)
    root.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    for problem, scheme, module, opts, nxs in (QUICK if a.quick else RUNS):
        if a.only and problem != a.only:
            continue
        for nx in nxs:
            tag = f"{problem}_{scheme}_nx{nx}".replace("=", "-").replace("+", "_")
            out = root / tag
            meta = out / "peer_run.json"
            if meta.exists():
                continue
            cmd = command(a.python, module, opts, nx, out)
            t0 = time.time()
            p = subprocess.run(cmd, capture_output=True, text=True, env=env)
            log = p.stdout + p.stderr
            took = re.findall(r"Run took:\s*([0-9.]+)\s*secs", log)
            steps = re.findall(r"Iteration\s+(\d+)", log)
            out.mkdir(parents=True, exist_ok=True)
            (out / "pysph.log").write_text(log)
            rec = dict(problem=problem, scheme=scheme, module=module, options=opts, nx=nx,
                       command=" ".join(cmd if module not in ("poiseuille", "couette")
                                        else ["python", "scripts/peers/run_pysph.py (driver)", module, str(nx)] + opts),
                       returncode=p.returncode, solve_seconds=float(took[-1]) if took else None,
                       wall_seconds=time.time() - t0, date=datetime.date.today().isoformat(),
                       version="1.0b2", code="PySPH")
            meta.write_text(json.dumps(rec, indent=1))
            print(json.dumps(rec), flush=True)


if __name__ == "__main__":
    main()
