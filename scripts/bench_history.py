#!/usr/bin/env python3
"""Tracked benchmarks: runs `cargo bench --bench step` on 1 thread and on all threads,
appends the criterion medians of this revision to reports/bench/history.csv, and prints
each benchmark's ratio to the last committed revision in the file, and the ratios measured
within this run: paper-adami against the naive fused loop (`naive/fused_gather`), and all
threads against one.

    python3 scripts/bench_history.py            # run, record, compare
    python3 scripts/bench_history.py --compare  # compare the last two revisions only

Medians from different sessions on a shared machine differ by noise as well as by code:
read a ratio as a regression only when it is well outside the spread of the history, and
confirm it side by side (criterion's --save-baseline / --baseline in one session).
"""
import csv, json, os, subprocess, sys, time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HIST = ROOT / "reports/bench/history.csv"
COLS = ["revision", "date", "threads", "group", "bench", "nx", "median_ns", "pairs", "pairs_per_s"]


def revision():
    """HEAD, read once before any bench runs (a commit made meanwhile must not split one
    measurement into two revisions), with +dirty when src or benches differ from it."""
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "src", "benches"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    return rev + ("+dirty" if dirty else "")


def measure(threads, rev):
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    start = time.time()
    subprocess.run(["cargo", "bench", "--bench", "step"], cwd=ROOT, env=env, check=True,
                   stdout=subprocess.DEVNULL)
    date = subprocess.run(["date", "-u", "+%Y-%m-%dT%H:%M"], capture_output=True, text=True).stdout.strip()
    rows = []
    for est in sorted((ROOT / "target/criterion").glob("*/*/*/new/estimates.json")):
        if est.stat().st_mtime < start:
            continue  # left by an older bench (a renamed group), not measured now
        bench_json = json.load(open(est.parent / "benchmark.json"))
        median = json.load(open(est))["median"]["point_estimate"]
        pairs = (bench_json.get("throughput") or {}).get("Elements", 0)
        group, bench, nx = est.parts[-5], est.parts[-4], est.parts[-3]
        rows.append(dict(revision=rev, date=date, threads=threads,
                         group=group, bench=bench, nx=nx, median_ns=f"{median:.0f}", pairs=pairs,
                         pairs_per_s=f"{pairs / median * 1e9:.4g}" if pairs else ""))
    return rows


def compare(rows):
    revs = []
    for r in rows:
        if r["revision"] not in revs:
            revs.append(r["revision"])
    if len(revs) < 2:
        print("one revision in the history: nothing to compare")
        return
    old, new = revs[-2], revs[-1]
    key = lambda r: (r["threads"], r["group"], r["bench"], r["nx"])
    base = {key(r): float(r["median_ns"]) for r in rows if r["revision"] == old}
    print(f"median time, {new} / {old} (below 1 is faster):")
    for r in rows:
        if r["revision"] == new and key(r) in base:
            print(f"  {r['threads']} thread(s) {r['group']}/{r['bench']}/{r['nx']}: "
                  f"{float(r['median_ns']) / base[key(r)]:.3f}")


def ratios(new):
    """The issue's within-run ratios: paper-adami against the naive fused loop (same bench
    run, same thread count; the naive loop is serial), and all threads against one."""
    t = {(r["threads"], r["group"], r["bench"], r["nx"]): float(r["pairs_per_s"] or 0) for r in new}
    for (th, g, b, nx), rate in sorted(t.items()):
        naive = t.get((th, "naive", "fused_gather", nx))
        if g == "paper-adami" and naive:
            print(f"  {th} thread(s) paper-adami/{b}/{nx}: {rate:.3g} pairs/s = {rate / naive:.2f}x "
                  f"the naive loop ({naive:.3g}) of the same run")
        one = t.get(("1", g, b, nx)) if th != "1" else None
        if one and g != "naive":
            print(f"  {g}/{b}/{nx}: {th} threads {rate / one:.2f}x one thread")


def main():
    rows = list(csv.DictReader(open(HIST))) if HIST.exists() else []
    if "--compare" not in sys.argv:
        rev = revision()
        new = measure(1, rev) + measure(os.cpu_count() or 1, rev)
        rows += [{k: str(v) for k, v in r.items()} for r in new]
        HIST.parent.mkdir(parents=True, exist_ok=True)
        tmp = HIST.with_suffix(".tmp")
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLS)
            w.writeheader()
            w.writerows(rows)
        tmp.replace(HIST)
        for r in new:
            print(f"{r['threads']} thread(s) {r['group']}/{r['bench']}/{r['nx']}: "
                  f"{float(r['median_ns']) / 1e6:.3f} ms, {r['pairs_per_s']} pairs/s")
        ratios([{k: str(v) for k, v in r.items()} for r in new])
    compare(rows)


if __name__ == "__main__":
    main()
