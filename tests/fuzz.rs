//! Property-based fuzz test of the command line and the variant files (issue 12): seeded
//! random mutations of valid argument lists and of the shipped variant files, run
//! in-process through `sphbench::cli::main` with a step cap. Every case must end in an exit
//! code (a one-line error or a run); none may panic, and nothing may be written outside the
//! case's own temporary folder.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len())]
    }
}

const NASTY: &[&str] = &[
    "-1",
    "0",
    "1",
    "3",
    "8",
    "12",
    "1e308",
    "-1e308",
    "inf",
    "-inf",
    "nan",
    "NaN",
    "1e-300",
    "5e-324",
    "abc",
    "",
    " ",
    "18446744073709551616",
    "9223372036854775807",
    "-0",
    "0.5",
    "1.3",
    "2",
    "100",
    "1e9",
    "../x",
    "/proc/xyz",
    "\"q\"",
    "[",
    "{}",
    "true",
    "ü",
    "cubic",
    "quintic",
    "adami",
    "paper",
    "recommended-summation",
    "monaghan",
    "summation-tvf",
];

const FLAGS: &[&str] = &[
    "--scene",
    "--variant",
    "--nx",
    "--re",
    "--t-end",
    "--cfl",
    "--fourier",
    "--c-over-u",
    "--h-over-dx",
    "--perturb",
    "--seed",
    "--dt",
    "--max-steps",
    "--threads",
    "--force",
    "--n",
    "--bogus",
];

fn base_args(rng: &mut Rng, variants: &[String]) -> Vec<String> {
    let scenes = [
        "stokes-mms",
        "cavity-re1",
        "cavity-re100",
        "taylor-green",
        "poiseuille",
        "couette",
    ];
    let mut a: Vec<String> = vec![
        "run".into(),
        "--scene".into(),
        rng.pick(&scenes).into(),
        "--variant".into(),
        variants[rng.below(variants.len())].clone(),
        "--nx".into(),
        rng.pick(&["8", "10", "12"]).into(),
        // Short enough to run within the step cap, so that cases reach the solver.
        "--t-end".into(),
        rng.pick(&["0.001", "0.002", "0.01"]).into(),
    ];
    if rng.below(4) == 0 {
        a = vec![
            "reference".into(),
            "--re".into(),
            rng.pick(NASTY).into(),
            "--n".into(),
            rng.pick(&["4", "5", "-2", "abc"]).into(),
        ];
    }
    a
}

fn mutate_args(rng: &mut Rng, a: &mut Vec<String>) {
    for _ in 0..1 + rng.below(3) {
        match rng.below(5) {
            0 if a.len() > 1 => {
                let i = 1 + rng.below(a.len() - 1);
                a[i] = rng.pick(NASTY).into();
            }
            1 if a.len() > 1 => {
                let i = 1 + rng.below(a.len() - 1);
                a.remove(i);
            }
            2 => {
                a.push(rng.pick(FLAGS).into());
                a.push(rng.pick(NASTY).into());
            }
            3 if a.len() > 2 => {
                let (i, j) = (1 + rng.below(a.len() - 1), 1 + rng.below(a.len() - 1));
                a.swap(i, j);
            }
            _ => {
                let i = 1 + rng.below(a.len().max(2) - 1);
                a.insert(i.min(a.len()), rng.pick(FLAGS).into());
            }
        }
    }
}

fn mutate_file(rng: &mut Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for _ in 0..1 + rng.below(3) {
        let i = rng.below(lines.len().max(1));
        match rng.below(5) {
            0 => {
                if let Some((k, _)) = lines.get(i).and_then(|l| l.split_once('=')) {
                    lines[i] = format!("{k}= {}", rng.pick(NASTY));
                }
            }
            1 if !lines.is_empty() => {
                lines.remove(i);
            }
            2 if !lines.is_empty() => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            3 => {
                let key = rng.pick(&[
                    "h_over_dx",
                    "wall_layers",
                    "delta",
                    "base",
                    "name",
                    "cfl",
                    "bogus",
                ]);
                let line = format!("{key} = {}", rng.pick(NASTY));
                lines.insert(i.min(lines.len()), line);
            }
            _ => {
                let line = rng.pick(&[
                    "[",
                    "[lennard_jones]",
                    "x = [1,",
                    "= 3",
                    "\"",
                    "name = \"../../evil\"",
                ]);
                lines.insert(i.min(lines.len()), line.into());
            }
        }
    }
    lines.join("\n")
}

fn snapshot(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn ten_thousand_mutations_never_panic_or_write_outside_their_folder() {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::env::set_var("SPHBENCH_VARIANTS", manifest.join("variants"));
    let before = (
        snapshot(manifest),
        snapshot(&manifest.join("variants")),
        snapshot(&manifest.join("reference_data")),
    );
    let tmp = tempfile::tempdir().unwrap();
    let texts: Vec<String> = std::fs::read_dir(manifest.join("variants"))
        .unwrap()
        .flatten()
        .map(|e| std::fs::read_to_string(e.path()).unwrap())
        .collect();
    // Quiet the default hook: a panic is counted, not printed 10 000 times.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = Rng(20261213);
    let (mut panics, mut ran) = (Vec::new(), 0usize);
    for case in 0..10_000 {
        let dir = tmp.path().join(format!("c{case}"));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("v.toml");
        let pick = rng.below(texts.len());
        std::fs::write(&file, mutate_file(&mut rng, &texts[pick])).unwrap();
        let variants = vec![
            file.to_string_lossy().into_owned(),
            "recommended-summation".into(),
            "paper+h_over_dx=1.6".into(),
        ];
        let mut args = base_args(&mut rng, &variants);
        mutate_args(&mut rng, &mut args);
        let mut full = vec!["sphbench".to_string()];
        full.extend(args.iter().cloned());
        full.extend([
            "--max-steps".into(),
            "40".into(),
            "--out".into(),
            dir.join("o").to_string_lossy().into_owned(),
        ]);
        match catch_unwind(AssertUnwindSafe(|| sphbench::cli::main(full.clone()))) {
            Ok(0) => ran += 1,
            Ok(_) => {}
            Err(_) => panics.push(full),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    std::panic::set_hook(hook);
    assert!(
        panics.is_empty(),
        "{} panics, first: {:?}",
        panics.len(),
        panics.first()
    );
    assert!(
        ran > 0,
        "no case ran: the fuzz test would not see a panic inside a run"
    );
    let after = (
        snapshot(manifest),
        snapshot(&manifest.join("variants")),
        snapshot(&manifest.join("reference_data")),
    );
    assert_eq!(before, after, "a case wrote outside its folder");
}
