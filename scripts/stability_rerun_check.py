#!/usr/bin/env python3
"""Reruns rows of reports/stability.csv drawn at random, half of them stable and half
failed, each with the `command` column as written, and checks that the run's summary.json
gives the same outcome, failure step and step count as the row.

    python3 scripts/stability_rerun_check.py [N=10] [SEED]
"""
import csv, json, random, shlex, subprocess, sys, tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target/release/sphbench"
n = int(sys.argv[1]) if len(sys.argv) > 1 else 10
rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else None)
rows = list(csv.DictReader(open(ROOT / "reports/stability.csv")))
stable = [r for r in rows if r["outcome"] == "stable"]
failed = [r for r in rows if r["outcome"] != "stable"]
picked = rng.sample(stable, min(n // 2, len(stable))) + rng.sample(failed, min(n - n // 2, len(failed)))
bad = 0
with tempfile.TemporaryDirectory() as tmp:
    for k, r in enumerate(picked):
        argv = shlex.split(r["command"])
        assert argv[0] == "sphbench", r["command"]
        out = Path(tmp) / f"r{k}"
        p = subprocess.run([str(BIN), *argv[1:], "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
        s = json.load(open(out / "summary.json")) if (out / "summary.json").exists() else {}
        got = (s.get("outcome"), s.get("failure_step"), s.get("steps"))
        want = (r["outcome"], int(r["failure_step"]) if r["failure_step"] else None, int(r["steps"]))
        ok = got == want
        bad += not ok
        print(f"{'ok ' if ok else 'BAD'} {want} vs {got}: {r['command']}")
print(f"{len(picked) - bad} of {len(picked)} rows reproduced")
sys.exit(1 if bad else 0)
