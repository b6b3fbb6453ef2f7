#!/usr/bin/env python3
"""Runs PySPH 1.0b2's own examples, unmodified, at several resolutions, one core each; scores
each run's particles with `sphbench score`; stores one row per run in
reference_data/peers/pysph_<problem>.csv: code, version, scheme, options, nx, steps, PySPH's
own solve time ("Run took": setup and code generation excluded), the machine's load, the
date, the exact command and the errors.

    python3 -m venv $VENV && $VENV/bin/pip install pysph==1.0b2 matplotlib
    $VENV/bin/python scripts/peers/run_pysph.py --out /tmp/peers [--only taylor-green] [--quick]

poiseuille and couette fix their resolution at module level (dx); the runner imports the
example and sets dx (and what the example derives from it at import) before it builds the
application, without touching the example's file. A run whose folder already holds
`peer_run.json` is not run again (the same command resumes); its row is scored and stored
again.
"""
import argparse, csv, datetime, io, json, os, re, subprocess, sys, time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent

# (problem, scheme label, example module, extra options, resolutions, scoring options):
# the scoring options bring PySPH's units to ours. PySPH's channels are 1 wide with
# nu = 0.01 and Vmax = 1.25e-4 (Re = 0.0125): L = 1, U = 1.25e-4, L^2/nu = 100 s.
CHANNEL = ["--speed-unit", "1.25e-4", "--time-unit", "100"]
TG = ["--tf", "2", "--re", "100"]
# Ratio-2 resolutions, for the three-grid statistics; the cheapest first.
RUNS = [
    ("poiseuille", "tvf", "poiseuille", ["--tf", "20"], [20, 40, 80], CHANNEL),
    ("couette", "tvf", "couette", ["--tf", "20"], [20, 40, 80], CHANNEL),
    ("taylor-green", "edac", "taylor_green", ["--scheme", "edac"] + TG, [20, 40, 80], []),
    ("cavity-re100", "tvf", "cavity", ["--scheme", "tvf", "--tf", "10", "--re", "100"], [20, 40, 80], []),
    ("taylor-green", "tvf", "taylor_green", ["--scheme", "tvf"] + TG, [20, 40, 80], []),
    ("taylor-green", "wcsph", "taylor_green", ["--scheme", "wcsph"] + TG, [20, 40, 80], []),
    ("taylor-green", "wcsph+kernel-correction=gradient", "taylor_green",
     ["--scheme", "wcsph", "--kernel-correction", "gradient"] + TG, [20, 40, 80], []),
    ("cavity-re100", "edac", "cavity", ["--scheme", "edac", "--tf", "10", "--re", "100"], [10, 20, 40], []),
]
# The race's two peers, at the examples' default resolution (`study::race::RACE_PEERS`):
# their times are ratios in race.md, so run them on an idle machine (`--race`).
RACE = [
    ("taylor-green", "edac", "taylor_green", ["--scheme", "edac"] + TG, [50], []),
    ("cavity-re100", "tvf", "cavity", ["--scheme", "tvf", "--tf", "10", "--re", "100"], [50], []),
]
QUICK = [("taylor-green", "edac", "taylor_green", ["--scheme", "edac", "--tf", "2", "--re", "100"], [20], [])]
# A steady problem is scored on the mean of its last outputs (PySPH's own cavity
# post-processing averages the last 5).
STEADY_OUTPUTS = {"cavity-re100": 5}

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

COLUMNS = ["peer", "code", "version", "scheme", "options", "scene", "nx", "steps", "wall_seconds",
           "load", "date", "command", "u_rms", "v_rms", "u_rms_ghia", "v_rms_ghia", "l2", "linf"]


def command(py, module, opts, nx, out):
    if module in ("poiseuille", "couette"):
        return [py, "-c", DRIVER, module, str(nx)] + opts + ["-d", str(out)]
    return [py, "-m", f"pysph.examples.{module}", "--nx", str(nx)] + opts + ["-d", str(out)]


def shown(cmd, module, nx, opts):
    """The command as a reader would type it (the driver's source is not a word to show)."""
    if module in ("poiseuille", "couette"):
        return " ".join(["python3 scripts/peers/run_pysph.py (driver)", module, str(nx)] + opts)
    return " ".join(["python3"] + cmd[1:-2])


def run(a, problem, scheme, module, opts, nx, out):
    """Runs PySPH once into `out` (unless it holds peer_run.json); the run's record."""
    meta = out / "peer_run.json"
    if meta.exists():
        return json.loads(meta.read_text())
    cmd = command(a.python, module, opts, nx, out)
    load = os.getloadavg()[0]
    p = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    log = p.stdout + p.stderr
    took = re.findall(r"Run took:\s*([0-9.]+)\s*secs", log)
    out.mkdir(parents=True, exist_ok=True)
    (out / "pysph.log").write_text(log)
    rec = dict(problem=problem, scheme=scheme, module=module, options=" ".join(opts), nx=nx,
               command=shown(cmd, module, nx, opts), returncode=p.returncode,
               solve_seconds=float(took[-1]) if took else None, load=round(load, 2),
               date=datetime.date.today().isoformat(), version="1.0b2", code="PySPH")
    meta.write_text(json.dumps(rec, indent=1))
    return rec


def field(a, out, k):
    """The last k outputs' real fluid particles as field CSV text, and the last one's step."""
    ex = [a.python, str(HERE / "export_field.py"), str(out), "--last", str(k)]
    p = subprocess.run(ex, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(p.stderr.strip())
    steps = int(re.findall(r"step (\d+)", p.stderr)[-1])
    return p.stdout, steps


def score(a, problem, nx, extra, csv_text, out):
    """`sphbench score` on the field: its summary.json."""
    f = out / "field.csv"
    f.write_text(csv_text)
    cmd = [a.sphbench, "score", "--scene", problem, "--nx", str(nx), "--field", str(f),
           "--out", str(out / "scored"), "--force"] + extra
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if p.returncode != 0:
        raise RuntimeError(p.stderr.strip())
    return json.loads((out / "scored" / "summary.json").read_text())


def store(rows, problem):
    """Writes reference_data/peers/pysph_<problem>.csv, one row per (scheme, nx)."""
    path = ROOT / "reference_data" / "peers" / f"pysph_{problem}.csv"
    old = []
    if path.exists():
        lines = [l for l in path.read_text().splitlines() if not l.startswith("#")]
        old = list(csv.DictReader(lines))
    keep = {(r["scheme"], str(r["nx"])): r for r in old}
    for r in rows:
        keep[(r["scheme"], str(r["nx"]))] = r
    body = io.StringIO()
    w = csv.DictWriter(body, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for key in sorted(keep, key=lambda k: (k[0], int(k[1]))):
        w.writerow({c: keep[key].get(c, "") for c in COLUMNS})
    head = (f"# PySPH {problem}: PySPH 1.0b2's own examples, unmodified, run by\n"
            "# scripts/peers/run_pysph.py, one core each (OMP_NUM_THREADS=1). wall_seconds is PySPH's\n"
            "# own solve time (\"Run took\": setup and code generation excluded); load is the machine's\n"
            "# one-minute load average when the run started (2 cores: above 1.5 the run shared its core\n"
            "# and its time is an upper bound). Errors are `sphbench score` on the exported particles\n"
            "# (scripts/peers/export_field.py), by the metric of our own runs.\n")
    path.write_text(head + body.getvalue())
    return path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True, help="where PySPH writes (outside the repository)")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--sphbench", default=str(ROOT / "target" / "release" / "sphbench"))
    ap.add_argument("--only", default=None, help="one problem")
    ap.add_argument("--quick", action="store_true", help="one small taylor-green run")
    ap.add_argument("--race", action="store_true", help="only the race's two peers (run them on an idle machine)")
    a = ap.parse_args()
    root = Path(a.out)
    root.mkdir(parents=True, exist_ok=True)
    plan = QUICK if a.quick else RACE if a.race else RUNS + RACE
    for problem, scheme, module, opts, nxs, extra in plan:
        if a.only and problem != a.only:
            continue
        rows = []
        for nx in nxs:
            tag = f"{problem}_{scheme}_nx{nx}".replace("=", "-").replace("+", "_")
            out = root / tag
            rec = run(a, problem, scheme, module, opts, nx, out)
            if rec["solve_seconds"] is None:
                print(f"{tag}: PySPH did not finish (exit {rec['returncode']}; {out}/pysph.log)", flush=True)
                continue
            text, steps = field(a, out, STEADY_OUTPUTS.get(problem, 1))
            s = score(a, problem, nx, extra, text, out)
            e = s["errors"]
            rows.append(dict(peer=f"PySPH {module} ({scheme})", code=rec["code"], version=rec["version"],
                             scheme=scheme, options=rec["options"], scene=problem, nx=nx, steps=steps,
                             wall_seconds=rec["solve_seconds"], load=rec["load"], date=rec["date"],
                             command=rec["command"],
                             **{k: "" if e.get(k) is None else repr(e[k]) for k in
                                ("u_rms", "v_rms", "u_rms_ghia", "v_rms_ghia")},
                             l2="" if e.get("field_l2") is None else repr(e["field_l2"]),
                             linf="" if e.get("field_linf") is None else repr(e["field_linf"])))
            print(json.dumps(rows[-1]), flush=True)
        if rows:
            print(f"stored in {store(rows, problem)}", flush=True)


if __name__ == "__main__":
    main()
