//! Inputs once mishandled, each a regression test named for what it guards: errors that hid
//! their cause or said it twice, a silent failed write, a bare command, and relative paths in
//! variant files, which mean the same from every working folder.

use crate::common::*;

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A run into a variant file `spec`, from `cwd`, into `out`: its summary.json, or stderr.
fn tiny(spec: &str, cwd: &Path, out: &Path) -> Result<serde_json::Value, String> {
    let mut args = TINY_RUN.to_vec();
    args[4] = spec;
    let out = out.to_string_lossy().into_owned();
    args.push(&out);
    let o = sphbench(&args, cwd);
    if !o.status.success() {
        return Err(stderr(&o));
    }
    let text = std::fs::read_to_string(Path::new(&out).join("summary.json")).unwrap();
    Ok(serde_json::from_str(&text).unwrap())
}

/// The value of `key` in a summary's resolved variant, and where it came from.
fn key_of(summary: &serde_json::Value, key: &str) -> (String, String) {
    let keys = summary["variant_keys"].as_array().expect("variant_keys");
    let k = keys.iter().find(|k| k["key"] == key).expect("the key");
    let s = |f: &str| k[f].as_str().unwrap_or_default().to_string();
    (s("value"), s("from"))
}

#[test]
fn an_out_path_through_a_file_names_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("afile"), "mine").unwrap();
    let o = sphbench(&tiny_run("afile/sub"), tmp.path());
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("afile: exists and is not a folder"), "{e}");
    assert!(!e.contains("os error"), "{e}");
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("afile")).unwrap(),
        "mine"
    );
}

#[test]
fn an_error_says_its_cause_once() {
    let tmp = tempfile::tempdir().unwrap();
    // A variant file that cannot be read: the operating system's reason, said once.
    let mut args = tiny_run("out2");
    args[4] = "missing.toml";
    let e = stderr(&sphbench(&args, tmp.path()));
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
    // A base that is not there: the file and line that name it, said once.
    std::fs::write(tmp.path().join("child.toml"), "base = \"gone.toml\"\n").unwrap();
    let e = tiny("child.toml", tmp.path(), &tmp.path().join("o3")).unwrap_err();
    assert!(
        e.contains("child.toml line 1") && e.contains("gone.toml"),
        "{e}"
    );
    assert!(e.matches("gone.toml").count() <= 2, "{e}");
}

#[test]
fn help_that_cannot_be_written_says_why() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = Command::new(bin())
        .arg("--help")
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.starts_with("error: writing to standard output"), "{e}");
}

#[test]
fn a_bare_command_prints_the_usage_and_the_commands() {
    let tmp = tempfile::tempdir().unwrap();
    let o = sphbench(&[], tmp.path());
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    for word in ["Usage:", "Commands:", "convergence", "run"] {
        assert!(e.contains(word), "{word}: {e}");
    }
}

/// `dir/child.toml` names its base `sibling.toml` in each way a relative path can be
/// written; the working folder holds a decoy of that name with another value.
fn variant_tree(base: &str) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a/dir");
    std::fs::create_dir_all(&dir).unwrap();
    let body = |cfl: f64| format!("base = \"paper-adami\"\ncfl = {cfl}\n");
    std::fs::write(dir.join("sibling.toml"), body(0.2)).unwrap();
    std::fs::write(tmp.path().join("a/sibling.toml"), body(0.15)).unwrap();
    std::fs::write(tmp.path().join("sibling.toml"), body(0.15)).unwrap();
    let child = format!("name = \"child\"\nbase = \"{base}\"\nforce_cfl = 0.2\n");
    std::fs::write(dir.join("child.toml"), child).unwrap();
    tmp
}

#[test]
fn a_relative_base_resolves_beside_its_file_from_any_folder() {
    for base in [
        "sibling.toml",
        "./sibling.toml",
        "../dir/sibling.toml",
        "sibling",
    ] {
        let tmp = variant_tree(base);
        let a = tmp.path().join("a");
        let from = [
            (a.clone(), "dir/child.toml".to_string()),
            (a.join("dir"), "child.toml".to_string()),
            (tmp.path().to_path_buf(), "a/dir/child.toml".to_string()),
        ];
        for (i, (cwd, spec)) in from.iter().enumerate() {
            let s = tiny(spec, cwd, &tmp.path().join(format!("out{i}")))
                .unwrap_or_else(|e| panic!("base {base:?} from {}: {e}", cwd.display()));
            let (cfl, origin) = key_of(&s, "cfl");
            assert_eq!(cfl, "0.2", "base {base:?} from {}", cwd.display());
            assert!(origin.ends_with("sibling.toml line 2"), "{origin}");
            let (_, own) = key_of(&s, "force_cfl");
            assert!(own.ends_with("child.toml line 3"), "{own}");
            let files = s["variant_files"].as_array().unwrap();
            assert_eq!(files.len(), 3, "child, sibling, paper-adami: {files:?}");
            assert!(files[1].as_str().unwrap().ends_with("a/dir/sibling.toml"));
        }
    }
}

#[test]
fn a_cycle_through_relative_names_is_called_a_cycle() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("v");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("x.toml"), "base = \"./y.toml\"\n").unwrap();
    std::fs::write(dir.join("y.toml"), "base = \"../v/x.toml\"\n").unwrap();
    let e = tiny("v/x.toml", tmp.path(), &tmp.path().join("o")).unwrap_err();
    assert!(e.contains("comes back"), "{e}");
    assert!(!e.contains("No such file"), "{e}");
}

#[test]
fn overrides_say_where_each_key_came_from() {
    let tmp = tempfile::tempdir().unwrap();
    let s = tiny("paper-adami+cfl=0.2", tmp.path(), &tmp.path().join("o")).unwrap();
    assert_eq!(
        key_of(&s, "cfl"),
        ("0.2".into(), "override 'cfl=0.2'".into())
    );
    let (_, kernel) = key_of(&s, "kernel");
    assert!(
        kernel.contains("paper") && kernel.contains(".toml line"),
        "{kernel}"
    );
    assert_eq!(s["variant"], "paper-adami+cfl=0.2");
}

/// A file whose name holds a '+' is the file, not a name and an override; overrides after
/// it still apply. A path without its ".toml" is pointed at the file it means.
#[test]
fn a_plus_in_a_file_name_is_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("a+b.toml"),
        "base = \"paper-adami\"\ncfl = 0.2\n",
    )
    .unwrap();
    let s = tiny("a+b.toml", tmp.path(), &tmp.path().join("o1")).unwrap();
    assert_eq!(key_of(&s, "cfl").0, "0.2");
    let s = tiny("a+b.toml+cfl=0.15", tmp.path(), &tmp.path().join("o2")).unwrap();
    assert_eq!(
        key_of(&s, "cfl"),
        ("0.15".into(), "override 'cfl=0.15'".into())
    );
    std::fs::copy(tmp.path().join("a+b.toml"), tmp.path().join("x.toml")).unwrap();
    let e = tiny("./x", tmp.path(), &tmp.path().join("o3")).unwrap_err();
    assert!(e.contains("did you mean './x.toml'"), "{e}");
}
