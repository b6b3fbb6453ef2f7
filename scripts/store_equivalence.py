#!/usr/bin/env python3
"""Shows that the numerics at this revision give an earlier revision's numbers, and records it.

A change meant to be fast and bit-for-bit the same (a faster list build, a reordered loop)
still changes the numerics revision, and with it every store key: the studies would rerun
hours of work to get the same numbers. This script reruns, with `sphbench run` on one thread
each (--jobs at a time, by default the core count), every record of the earlier revision in the store whose recorded wall
time is at most --budget seconds: every problem, family and component at the coarse
resolutions. It compares each number of each summary with its record (all but the wall
time). A record the convergence plan uses is rerun under the name the plan gives its key
(convergence.csv beside the store), any other under its own: a variant file edited since the
record was made, as `recommended`'s was, no longer resolves to the record's settings under its
old name. Only when every one is equal does it append a line to the store's equivalent.csv,

    NEW,OLD,EXCEPT,<how many runs were compared, when, with what command>

after which the studies at NEW reuse OLD's records. A reused record keeps the revision it was
computed at, and the convergence report says how many rows came from which revision.

A change meant to alter one component only (a faster exp, which only the Gaussian kernel
calls) is shown with --except kernel=gaussian: that component's records are neither rerun
nor reused, and the studies rerun them at NEW. One problem's change (its start) is shown
the same way with --except scene=taylor-green.

    python3 scripts/store_equivalence.py --from src-1f1375e10bd1afee [--budget 20] [--except kernel=gaussian] [--store reports/store]
"""
import argparse, concurrent.futures as cf, csv, datetime, glob, json, math, os, subprocess, sys, tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target/release/sphbench"
# Record field -> where the summary holds it.
FIELDS = {
    "status": ("status",), "reason": ("reason",), "steps": ("steps",),
    "simulated_time": ("simulated_time_scaled",), "soft_failure": ("soft_failure", "kind"),
    "u_rms": ("errors", "u_rms"), "v_rms": ("errors", "v_rms"),
    "u_rms_ghia": ("errors", "u_rms_ghia"), "v_rms_ghia": ("errors", "v_rms_ghia"),
    "u_sem": ("errors", "u_sem"), "v_sem": ("errors", "v_sem"),
    "field_rms": ("errors", "field_rms"), "steady_resolution": ("steady_resolution",),
}


# The component families a record names (the variant keys of src/registry.rs), and its
# problem: what an exception may name.
FAMILIES = ("kernel", "density", "viscosity", "wall", "eos", "integrator", "scene")


def current_revision():
    out = subprocess.run([BIN, "list"], capture_output=True, text=True, check=True).stdout
    line = [l for l in out.splitlines() if l.startswith("numerics revision:")][0]
    return line.split()[2]


def get(d, path):
    for k in path:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def same(a, b):
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return a is None and b is None
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def rerun(rec, spec, tmp):
    out = Path(tmp) / rec["key"]
    cmd = [str(BIN), "run", "--scene", rec["scene"], "--variant", spec,
           "--nx", str(rec["nx"]), "--threads", "1", "--out", str(out)]
    if rec.get("dt") is not None:
        cmd += ["--dt", repr(rec["dt"])]
    if rec.get("t_end") is not None:
        cmd += ["--t-end", repr(rec["t_end"])]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        # A refused run is a `failed` record with the refusal as its reason.
        return rec, None, p.stderr.strip().splitlines()[-1:] or ["(no message)"]
    s = json.load(open(out / "summary.json"))
    now = {f: get(s, path) for f, path in FIELDS.items()}
    # The last scored checkpoint of a transient problem.
    last = (s.get("checkpoints") or [{}])[-1]
    now.update(l2=last.get("l2"), linf=last.get("linf"), decay_rate_error=last.get("decay_rate_error"))
    bad = [f"{f}: record {rec.get(f)!r}, now {v!r}" for f, v in now.items() if not same(rec.get(f), v)]
    return rec, s, bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--from", dest="old", required=True, help="the earlier numerics revision")
    ap.add_argument("--budget", type=float, default=20.0, help="largest recorded wall time rerun, s")
    ap.add_argument("--store", default=str(ROOT / "reports/store"))
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--except", dest="exc", default="", metavar="FAMILY=COMPONENT",
                    help="the one component or problem the change touched, e.g. kernel=gaussian, scene=taylor-green")
    a = ap.parse_args()
    family, _, component = a.exc.partition("=")
    if a.exc and (family not in FAMILIES or not component):
        sys.exit(f"--except {a.exc!r}: expected FAMILY=COMPONENT with FAMILY one of {', '.join(FAMILIES)}")
    new = current_revision()
    recs = [json.load(open(f)) for f in glob.glob(f"{a.store}/*.json")]
    report = Path(a.store).parent / "convergence.csv"
    named = {row["key"]: row["spec"] for row in csv.DictReader(open(report))} if report.is_file() else {}
    recs = [r for r in recs if r["revision"] == a.old and not (a.exc and r.get(family) == component)]
    spec = {r["key"]: named.get(r["key"], r["spec"]) for r in recs}
    pick = sorted((r for r in recs if (r["wall_seconds"] or 0) <= a.budget and r["status"] != "failed"),
                  key=lambda r: -(r["wall_seconds"] or 0))
    print(f"{new} against {a.old}: {len(pick)} of its {len(recs)} records rerun (wall time <= {a.budget} s)")
    if not pick:
        sys.exit("nothing to compare")
    differ = 0
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(a.jobs) as pool:
        for k, (rec, s, bad) in enumerate(pool.map(lambda r: rerun(r, spec[r["key"]], tmp), pick), 1):
            ok = s is not None and not bad
            differ += not ok
            print(f"[{k}/{len(pick)}] {'same' if ok else 'DIFFERS'} {rec['scene']} {spec[rec['key']]} nx={rec['nx']}"
                  + ("" if ok else "\n    " + "\n    ".join(bad)), flush=True)
    scenes = sorted({r["scene"] for r in pick})
    if differ:
        sys.exit(f"{differ} of {len(pick)} runs differ: {new} does not reproduce {a.old}; nothing recorded")
    path = Path(a.store) / "equivalent.csv"
    if not path.exists():
        path.write_text("revision,same_numbers_as,except,evidence\n")
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    evidence = (f"{len(pick)} of {len(recs)} records rerun equal in every number ({len(scenes)} problems; "
                f"wall time <= {a.budget:g} s) on {when} by scripts/store_equivalence.py --from {a.old} --budget {a.budget:g}"
                + (f" --except {a.exc}" if a.exc else ""))
    with open(path, "a") as f:
        f.write(f"{new},{a.old},{a.exc},{evidence}\n")
    print(f"all {len(pick)} equal; recorded in {path}")


if __name__ == "__main__":
    main()
