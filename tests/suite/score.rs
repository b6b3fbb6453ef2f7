//! `sphbench score`: a run's own field scores as the run did, from CSV and from VTU; bad
//! fields are refused in one line that names the place.

use super::common::*;

/// `sphbench score ARGS --out DIR`, which must succeed: its summary.json.
fn score_ok(args: &[&str], out: &Path) -> serde_json::Value {
    let o = Command::new(bin())
        .arg("score")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{args:?}: {err}");
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn close(a: &serde_json::Value, b: &serde_json::Value, what: &str) {
    let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
    assert!(
        (a - b).abs() <= 1e-12 * b.abs(),
        "{what}: score {a:e}, run {b:e}"
    );
}

/// Taylor–Green to t = 1 (a checkpoint) and Poiseuille to its steady state: scoring the run's
/// field.csv gives the run's field L2 and L∞ to round-off; the VTU frame of the checkpoint
/// gives them too.
#[test]
fn a_runs_own_field_scores_as_the_run_did() {
    let (_t1, tg, run) = run_ok(&[
        "--scene",
        "taylor-green",
        "--nx",
        "10",
        "--variant",
        "recommended",
        "--t-end",
        "1",
        "--vtk",
    ]);
    let s = score_ok(
        &[
            "--scene",
            "taylor-green",
            "--field",
            tg.join("field.csv").to_str().unwrap(),
        ],
        &tg.join("scored"),
    );
    for key in ["field_l2", "field_linf"] {
        close(&s["errors"][key], &run["errors"][key], key);
    }
    close(
        &s["checkpoints"][0]["l2"],
        &run["checkpoints"][0]["l2"],
        "checkpoint l2",
    );
    assert_eq!(s["nx"], 10, "nx from the point count");
    let mut frames: Vec<_> = std::fs::read_dir(tg.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains("fluid_"))
        .collect();
    frames.sort();
    let last = frames.last().unwrap().to_str().unwrap();
    let v = score_ok(
        &["--scene", "taylor-green", "--field", last, "--t", "1"],
        &tg.join("scored-vtu"),
    );
    close(
        &v["errors"]["field_l2"],
        &run["errors"]["field_l2"],
        "VTU field_l2",
    );
    let (_t2, ch, run) = run_ok(&[
        "--scene",
        "poiseuille",
        "--nx",
        "8",
        "--variant",
        "recommended",
    ]);
    let s = score_ok(
        &[
            "--scene",
            "poiseuille",
            "--field",
            ch.join("field.csv").to_str().unwrap(),
        ],
        &ch.join("scored"),
    );
    for key in ["field_l2", "field_linf"] {
        close(&s["errors"][key], &run["errors"][key], key);
    }
}

/// A 10 × 10 lattice of the unit square as field CSV rows, `t` first if given.
fn lattice(t: Option<f64>) -> Vec<String> {
    (0..100)
        .map(|k| {
            let (x, y) = ((k % 10) as f64 * 0.1 + 0.05, (k / 10) as f64 * 0.1 + 0.05);
            let row = format!("{x},{y},{},{}", 0.1 * y, -0.1 * x);
            t.map_or(row.clone(), |t| format!("{t},{row}"))
        })
        .collect()
}

/// `score` on `rows` under `header`: it fails with one line containing `needle`, and writes
/// nothing.
fn refuses(scene: &str, header: &str, rows: &[String], needle: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("f.csv");
    std::fs::write(&f, format!("{header}\n{}\n", rows.join("\n"))).unwrap();
    let out = tmp.path().join("o");
    let o = Command::new(bin())
        .args(["score", "--scene", scene, "--field"])
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{needle}: should fail");
    assert!(err.contains(needle), "expected '{needle}' in: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(!out.exists(), "{needle}: an output folder was left");
}

#[test]
fn bad_fields_are_refused_naming_the_place() {
    let mut rows = lattice(None);
    rows[3] = "0.35,0.05,NaN,0".into();
    refuses(
        "cavity-re100",
        "x,y,u,v",
        &rows,
        "line 5: column 'u': NaN is not finite",
    );
    rows[3] = "0.35,0.05,0.1".into();
    refuses("cavity-re100", "x,y,u,v", &rows, "line 5: 3 cells");
    refuses("cavity-re100", "x,y,u,w", &lattice(None), "no column 'v'");
    let mut rows = lattice(None);
    rows[7] = "1.2,0.05,0,0".into();
    refuses("cavity-re100", "x,y,u,v", &rows, "line 9 of a CSV");
    refuses(
        "cavity-re100",
        "x,y,u,v",
        &lattice(None)[..10],
        "10 points, fewer than 16",
    );
    refuses(
        "taylor-green",
        "t,x,y,u,v",
        &lattice(Some(1.5)),
        "t = 1.5 is not a time taylor-green scores (1, 2",
    );
    refuses("taylor-green", "x,y,u,v", &lattice(None), "has no time");
}

/// A steady problem's times are averaged on the centrelines: two equal times score as one.
#[test]
fn a_steady_fields_times_are_averaged() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, two) = (tmp.path().join("one.csv"), tmp.path().join("two.csv"));
    let head = "t,x,y,u,v\n";
    std::fs::write(&one, format!("{head}{}\n", lattice(Some(1.0)).join("\n"))).unwrap();
    let both: Vec<String> = lattice(Some(1.0))
        .into_iter()
        .chain(lattice(Some(2.0)))
        .collect();
    std::fs::write(&two, format!("{head}{}\n", both.join("\n"))).unwrap();
    let score = |f: &Path, out: &str| {
        score_ok(
            &["--scene", "cavity-re100", "--field", f.to_str().unwrap()],
            &tmp.path().join(out),
        )
    };
    let (a, b) = (score(&one, "a"), score(&two, "b"));
    close(&b["errors"]["u_rms"], &a["errors"]["u_rms"], "u_rms");
    close(
        &b["errors"]["v_rms_last"],
        &a["errors"]["v_rms"],
        "v_rms_last",
    );
}

/// Without PySPH, `peers` renders the stored rows, says that they are stored, and succeeds.
#[test]
fn peers_without_pysph_renders_the_stored_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = Command::new(bin())
        .args(["peers", "--python", "/nonexistent/python3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        said.contains("nothing was rerun: these are the stored rows"),
        "{said}"
    );
    let md = std::fs::read_to_string(out.join("peers.md")).unwrap();
    assert!(
        md.contains("## cavity-re100") && md.contains("## taylor-green"),
        "{md}"
    );
}
