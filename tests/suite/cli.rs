//! The command line: bad input refused in one line before any work, output folders never destroyed, emitted Slurm scripts.

use super::common::*;

/// Runs `args` in a fresh folder holding variant files derived from paper.toml and a
/// corrupt FD cache; the command must fail with one line containing `needle`, without a
/// panic, and leave no output folder.
fn refuses(args: &[&str], needle: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let paper =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/variants/paper.toml"))
            .unwrap();
    let adami = "wall = \"adami\"";
    for (file, text) in [
        (
            "typo.toml",
            paper.replace("kernel = \"cubic\"", "kernel = \"cubik\""),
        ),
        ("extra.toml", paper.clone() + "\nbogus = 1\n"),
        (
            "hdx.toml",
            paper.replace("delta = 0.01", "delta = 0.01\nh_over_dx = -1.3"),
        ),
        (
            "dup.toml",
            paper.replace("delta = 0.01", "delta = 0.01\ndelta = 0.02"),
        ),
        (
            "type.toml",
            paper.replace("delta = 0.01", "delta = \"small\""),
        ),
        (
            "escape.toml",
            paper.replace("name = \"paper\"", "name = \"../../evil\""),
        ),
        (
            "layers.toml",
            paper.replace(
                "wall = \"lennard-jones\"",
                &format!("{adami}\nwall_layers = 100000"),
            ),
        ),
        (
            "layers63.toml",
            paper.replace(
                "wall = \"lennard-jones\"",
                &format!("{adami}\nwall_layers = 9223372036854775808"),
            ),
        ),
        (
            "layers1.toml",
            paper.replace(
                "wall = \"lennard-jones\"",
                &format!("{adami}\nwall_layers = 1"),
            ),
        ),
        ("broken.toml", "name = \"x\"\nkernel = [".to_string()),
    ] {
        // Each file under its own name (a file may not pass for variants/paper.toml).
        let own = format!("name = \"{}\"", file.trim_end_matches(".toml"));
        std::fs::write(d.join(file), text.replace("name = \"paper\"", &own)).unwrap();
    }
    std::fs::create_dir(d.join("reference_data")).unwrap();
    let cache = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reference_data/fd_cavity_re100.csv"
    ))
    .unwrap();
    let mut lines: Vec<String> = cache.lines().map(String::from).collect();
    let k = lines.iter().position(|l| l.starts_with("u,")).unwrap() + 3;
    let f: Vec<&str> = lines[k].split(',').collect();
    lines[k] = format!("{},{},NaN", f[0], f[1]);
    std::fs::write(
        d.join("reference_data/fd_cavity_re100.csv"),
        lines.join("\n") + "\n",
    )
    .unwrap();
    let o = sphbench(args, d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} should fail");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: expected '{needle}' in: {err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    assert!(!d.join("o").exists(), "{args:?} left an output folder");
}

/// One named test per case of the bad-input issue: `name: [args] => "what the error says"`.
macro_rules! refusals {
    ($($name:ident: [$($a:expr),*] => $needle:expr;)*) => {
        $(#[test] fn $name() { refuses(&[$($a),*], $needle); })*
    };
}

refusals! {
    unknown_scene_suggests_the_nearest: ["run", "--scene", "cavity-re10", "--out", "o"] => "did you mean 'cavity-re1'";
    unknown_variant_suggests_the_nearest: ["run", "--scene", "stokes-mms", "--variant", "papr", "--out", "o"] => "did you mean 'paper'";
    unknown_component_lists_the_allowed: ["run", "--scene", "stokes-mms", "--variant", "typo.toml", "--out", "o"] => "allowed: cubic, quintic, wendland-c2, wendland-c4, gaussian (did you mean 'cubic'?)";
    unknown_key_is_named: ["run", "--scene", "stokes-mms", "--variant", "extra.toml", "--out", "o"] => "bogus";
    negative_h_over_dx_is_refused: ["run", "--scene", "stokes-mms", "--variant", "hdx.toml", "--out", "o"] => "h_over_dx";
    malformed_file_names_the_file: ["run", "--scene", "stokes-mms", "--variant", "broken.toml", "--out", "o"] => "broken.toml";
    duplicate_key_names_key_and_line: ["run", "--scene", "stokes-mms", "--variant", "dup.toml", "--out", "o"] => "line 10: duplicate key 'delta'";
    type_error_names_key_and_line: ["run", "--scene", "stokes-mms", "--variant", "type.toml", "--out", "o"] => "delta (type.toml line 9)";
    name_with_a_path_is_refused: ["run", "--scene", "stokes-mms", "--variant", "escape.toml", "--out", "o"] => "name";
    huge_wall_layers_is_refused_before_allocating: ["run", "--scene", "stokes-mms", "--variant", "layers.toml", "--out", "o"] => "wall_layers";
    wall_layers_2_pow_63_does_not_wrap: ["run", "--scene", "stokes-mms", "--variant", "layers63.toml", "--out", "o"] => "wall_layers";
    wall_layers_short_of_the_support_is_refused: ["run", "--scene", "stokes-mms", "--variant", "layers1.toml", "--out", "o"] => "wall_layers";
    h_over_dx_100_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=100", "--out", "o"] => "[0.8, 3]";
    h_over_dx_0_05_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=0.05", "--out", "o"] => "[0.8, 3]";
    h_over_dx_1e_minus_9_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=1e-9", "--out", "o"] => "[0.8, 3]";
    h_over_dx_denormal_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=5e-324", "--out", "o"] => "5e-324";
    delta_1e308_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+delta=1e308", "--out", "o"] => "delta";
    extreme_floats_print_short: ["run", "--scene", "stokes-mms", "--variant", "paper+delta=1e300", "--out", "o"] => "1e300";
    nx_below_the_minimum_is_refused: ["run", "--scene", "stokes-mms", "--nx", "3", "--out", "o"] => "nx";
    negative_re_is_refused: ["run", "--scene", "cavity-re100", "--re", "-5", "--out", "o"] => "invalid value for re: -5";
    minus_inf_re_is_a_value_not_a_flag: ["run", "--scene", "cavity-re100", "--re", "-inf", "--out", "o"] => "re: -inf";
    tiny_re_is_refused_not_hung: ["run", "--scene", "cavity-re1", "--re", "1e-300", "--out", "o"] => "re: 1e-300";
    huge_re_is_refused: ["run", "--scene", "cavity-re1", "--re", "1e300", "--out", "o"] => "re: 1e300";
    step_cap_is_said_before_work: ["run", "--scene", "cavity-re1", "--max-steps", "10", "--out", "o"] => "cap of 10";
    out_in_proc_fails_before_work: ["run", "--scene", "stokes-mms", "--out", "/proc/xyz"] => "/proc/xyz";
    nan_in_a_cache_row_rejects_the_cache: ["run", "--scene", "cavity-re100", "--nx", "8", "--out", "o"] => "fd_cavity_re100.csv: its checksum does not match";
    reference_negative_re_is_refused: ["reference", "--re", "-1", "--out", "o"] => "re = -1";
    reference_odd_grid_is_refused: ["reference", "--re", "100", "--n", "5", "--out", "o"] => "n = 5";
    missing_variant_file_prints_its_cause_once: ["run", "--scene", "stokes-mms", "--variant", "nothere.toml", "--out", "o"] => "nothere.toml";
    shard_zero_is_refused: ["convergence", "--quick", "--shard", "0/2", "--out", "o"] => "1 <= I <= N";
    shard_past_its_count_is_refused: ["convergence", "--quick", "--shard", "3/2", "--out", "o"] => "1 <= I <= N";
    merge_of_a_folder_without_a_store_is_refused: ["merge", "reference_data", "--quick", "--out", "o"] => "holds no result store";
    jobs_zero_is_refused_before_claiming_the_output: ["stability", "--quick", "--jobs", "0", "--out", "o"] => "jobs: 0";
    jobs_300_is_refused_before_claiming_the_output: ["convergence", "--quick", "--jobs", "300", "--out", "o"] => "jobs: 300";
    emit_slurm_zero_is_refused_before_claiming_the_output: ["convergence", "--quick", "--emit-slurm", "0", "--out", "o"] => "emit-slurm: 0";
    vtk_every_zero_is_refused: ["run", "--scene", "stokes-mms", "--vtk", "--every", "0", "--out", "o"] => "every";
}

/// Writing to a closed pipe or a full device is not a panic.
#[test]
fn closed_stdout_is_quiet() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    if let Ok(f) = full {
        let o = Command::new(bin()).arg("list").stdout(f).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{err}");
    }
    let mut child = Command::new(bin())
        .arg("list")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
}

fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(tree(&p));
        } else {
            out.push((p.clone(), std::fs::read(&p).unwrap()));
        }
    }
    out.sort();
    out
}

/// `--out` at a folder sphbench did not write, at a regular file, or at the working folder:
/// refused before any work with one line that names `--force`, and left byte for byte as it
/// was. A failed run never replaces a previous good output.
#[test]
fn out_never_destroys_what_sphbench_did_not_write() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let user = d.join("thesis");
    std::fs::create_dir_all(user.join("chapters")).unwrap();
    std::fs::write(user.join("chapters/one.tex"), "precious").unwrap();
    std::fs::write(d.join("notes.txt"), "also precious").unwrap();
    let before = tree(d);
    let manifest = env!("CARGO_MANIFEST_DIR");
    let variant = format!("{manifest}/variants/paper-adami.toml");
    for out in ["thesis", "notes.txt", "."] {
        let o = Command::new(bin())
            .args([
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                &variant,
                "--nx",
                "12",
                "--out",
                out,
            ])
            .current_dir(d)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{out}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{out}: {err}");
        if out == "thesis" {
            assert!(err.contains("--force"), "{err}");
        }
        assert_eq!(tree(d), before, "{out} changed the folder");
    }
    // A good run, then a failing one (the paper scheme cannot hold the cavity) into it.
    let ok = Command::new(bin())
        .args([
            "run",
            "--scene",
            "stokes-mms",
            "--variant",
            &variant,
            "--nx",
            "12",
            "--out",
            "r",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let good = tree(&d.join("r"));
    let bad = Command::new(bin())
        .args([
            "run",
            "--scene",
            "cavity-re100",
            "--variant",
            &format!("{manifest}/variants/paper.toml"),
            "--nx",
            "20",
            "--out",
            "r",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert_eq!(
        tree(&d.join("r")),
        good,
        "a failed run replaced a good output"
    );
    let names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.starts_with(".r.")),
        "left {names:?}"
    );
}

/// `--emit-slurm N` writes a job array of N tasks whose task i runs shard i/N, and a merge
/// that depends on the whole array with afterok; it runs nothing.
#[test]
fn emit_slurm_writes_an_array_and_a_dependent_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let o = sphbench(
        &["convergence", "--quick", "--out", "s", "--emit-slurm", "3"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |f: &str| std::fs::read_to_string(tmp.path().join("s/slurm").join(f)).unwrap();
    let shards = read("shards.sbatch");
    assert!(shards.contains("#SBATCH --array=1-3"));
    assert!(shards.contains("--shard \"$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\""));
    assert!(shards.contains("convergence --quick"));
    let merge = read("merge.sbatch");
    assert!(merge.contains(" merge --quick --out "));
    for i in 1..=3 {
        assert!(merge.contains(&format!("/shards/{i}")), "shard {i} merged");
    }
    assert!(read("submit.sh").contains("--dependency=afterok:"));
    assert!(!tmp.path().join("s/store").exists(), "nothing ran");
}
