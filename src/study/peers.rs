//! Peers' measured points (reference_data/peers/*.csv): another code's wall time and error
//! on one of our problems, measured side by side on this machine, for the work-precision
//! figures. Lines starting with `#` say how each was measured.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::study::analysis::gci::{analyse, Level};
use crate::study::analysis::verdicts::{PeerNote, SequenceRow};

/// One measured peer run.
#[derive(Clone, Debug, PartialEq)]
pub struct Peer {
    pub label: String,
    pub scene: String,
    pub nx: usize,
    pub wall_seconds: f64,
    pub steps: u64,
    /// Centreline RMS errors against our primary reference (steady problems).
    pub u_rms: Option<f64>,
    pub v_rms: Option<f64>,
    /// The particle L2 over max|v_exact| at the last scored time (transient problems).
    pub l2: Option<f64>,
    /// As `Record::error` scores our own runs: the L2 where there is one, else the mean of
    /// the u and v errors.
    pub error: f64,
    /// When it was measured, and the machine's one-minute load average as it started (above
    /// 1.5 on two cores, it shared its core), where the file says.
    pub date: Option<String>,
    pub load: Option<f64>,
}

/// reference_data/peers under the working folder if there, else under the build tree (the
/// rule the FD cache follows).
pub fn default_dir() -> PathBuf {
    let local = Path::new("reference_data");
    let root = if local.is_dir() {
        local.to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("reference_data")
    };
    root.join("peers")
}

/// Every peer row of the CSV files in `dir` (none if the folder does not exist).
pub fn load(dir: &Path) -> Result<Vec<Peer>> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let bad = |message: String| Error::Reference {
            path: f.clone(),
            message,
        };
        let text = crate::output::read_text(&f, 1 << 20).map_err(|e| bad(e.to_string()))?;
        out.extend(parse(&text).map_err(bad)?);
    }
    Ok(out)
}

fn parse(text: &str) -> std::result::Result<Vec<Peer>, String> {
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let head: Vec<&str> = lines.next().ok_or("no header")?.split(',').collect();
    let col = |name: &str| {
        head.iter()
            .position(|h| *h == name)
            .ok_or(format!("no column '{name}'"))
    };
    let (p, s, n, w, u, v) = (
        col("peer")?,
        col("scene")?,
        col("nx")?,
        col("wall_seconds")?,
        col("u_rms")?,
        col("v_rms")?,
    );
    let st = col("steps")?;
    // Optional: a file of steady problems has no L2 column; older files no date or load.
    let (l2_col, date_col, load_col) = (col("l2").ok(), col("date").ok(), col("load").ok());
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |k: usize| -> std::result::Result<f64, String> {
                let x: f64 = f
                    .get(k)
                    .ok_or(format!("short row: {l}"))?
                    .parse()
                    .map_err(|_| format!("bad number in: {l}"))?;
                (x.is_finite() && x >= 0.0)
                    .then_some(x)
                    .ok_or(format!("a finite number, not negative, is required: {l}"))
            };
            // An empty field is a metric the peer's problem does not have.
            let opt = |k: Option<usize>| match k.and_then(|k| f.get(k)) {
                None | Some(&"") => Ok(None),
                Some(_) => num(k.unwrap_or_default()).map(Some),
            };
            let text = |k: usize| -> std::result::Result<String, String> {
                let t = f.get(k).ok_or(format!("short row: {l}"))?;
                (t.len() <= 200 && !t.chars().any(char::is_control))
                    .then(|| t.to_string())
                    .ok_or(format!("not a plain label: {l}"))
            };
            let scene = text(s)?;
            if crate::problem::lookup(&scene).is_err() {
                return Err(format!("unknown scene '{scene}' in: {l}"));
            }
            let nx = num(n)?;
            if !(crate::problem::MIN_NX as f64..=crate::problem::MAX_NX as f64).contains(&nx) {
                return Err(format!("nx out of range in: {l}"));
            }
            let (u_rms, v_rms, l2) = (opt(Some(u))?, opt(Some(v))?, opt(l2_col)?);
            let error = match (l2, u_rms, v_rms) {
                (Some(e), ..) => e,
                (None, Some(a), Some(b)) => 0.5 * (a + b),
                _ => return Err(format!("neither l2 nor both u_rms and v_rms in: {l}")),
            };
            Ok(Peer {
                label: text(p)?,
                scene,
                nx: nx as usize,
                wall_seconds: num(w)?,
                steps: num(st)? as u64,
                u_rms,
                v_rms,
                l2,
                error,
                date: date_col.map(text).transpose()?.filter(|d| !d.is_empty()),
                load: opt(load_col)?,
            })
        })
        .collect()
}

/// Each peer (label) on each problem over its resolutions, as rows of the three-grid table:
/// the same statistics as our sequences, with no standard error (one run per level).
pub fn sequences(peers: &[Peer]) -> Vec<SequenceRow> {
    let mut groups: Vec<(&str, &str)> = Vec::new();
    for p in peers {
        if !groups.contains(&(p.label.as_str(), p.scene.as_str())) {
            groups.push((&p.label, &p.scene));
        }
    }
    groups
        .into_iter()
        .filter_map(|(label, scene)| {
            let mut here: Vec<&Peer> = peers
                .iter()
                .filter(|p| p.label == label && p.scene == scene)
                .collect();
            here.sort_by_key(|p| p.nx);
            let finest = *here.last()?;
            let levels: Vec<Level> = here
                .iter()
                .map(|p| Level {
                    nx: p.nx,
                    error: p.error,
                    se: 0.0,
                })
                .collect();
            Some(SequenceRow {
                variant: label.to_string(),
                scene: scene.to_string(),
                family: "peer".into(),
                seq: analyse(&levels),
                left_out: vec![],
                peer: Some(PeerNote {
                    wall_seconds: finest.wall_seconds,
                    measured: match here.iter().all(|p| p.timed_alone()) {
                        true => format!("measured {}", finest.measured()),
                        false => format!(
                            "measured {}; some times are upper bounds (reports/peers.md)",
                            finest.date.as_deref().unwrap_or("here")
                        ),
                    },
                }),
            })
        })
        .collect()
}

impl Peer {
    /// When it was measured, and whether it shared its core: one other one-thread job
    /// leaves it a core of its own on this 2-core machine, more does not.
    pub fn measured(&self) -> String {
        let date = self
            .date
            .clone()
            .unwrap_or_else(|| "date in its file".into());
        match self.load {
            Some(l) if l > 1.5 => format!("{date}, load {l:.1}: its time is an upper bound"),
            _ => date,
        }
    }

    /// Whether its time was measured on a core of its own.
    pub fn timed_alone(&self) -> bool {
        self.load.is_none_or(|l| l <= 1.5)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_peer_table_parses() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference_data/peers");
        let peers = load(&dir).unwrap();
        assert!(peers
            .iter()
            .any(|p| p.scene == "cavity-re100" && p.wall_seconds > 0.0));
    }

    #[test]
    fn bad_rows_are_refused() {
        assert!(
            parse("peer,scene,nx,steps,wall_seconds,u_rms,v_rms\nA,s,1,1,nan,0.1,0.1").is_err()
        );
        assert!(parse("peer,scene,nx,steps,wall_seconds,u_rms\nA,s,1,1,2,0.1").is_err());
        let ok = parse(
            "# c\npeer,scene,nx,steps,wall_seconds,u_rms,v_rms\nA,cavity-re100,50,9,2,0.1,0.3",
        )
        .unwrap();
        for row in [
            "A,cavity-re100,50,9,2,-0.1,0.3",
            "A,bogus,50,9,2,0.1,0.3",
            "A,cavity-re100,1e9,9,2,0.1,0.3",
        ] {
            assert!(
                parse(&format!(
                    "peer,scene,nx,steps,wall_seconds,u_rms,v_rms\n{row}"
                ))
                .is_err(),
                "{row}"
            );
        }
        assert!((ok[0].error - 0.2).abs() < 1e-15 && ok[0].nx == 50);
        let head = "peer,scene,nx,steps,wall_seconds,u_rms,v_rms,l2";
        let tg = parse(&format!("{head}\nA,taylor-green,50,9,2,,,0.0144")).unwrap();
        assert_eq!((tg[0].error, tg[0].u_rms), (0.0144, None));
        assert!(parse(&format!("{head}\nA,taylor-green,50,9,2,0.1,,")).is_err());
    }

    /// A peer over three resolutions is one row of the three-grid table, with its finest
    /// level's time and when it was measured.
    #[test]
    fn a_peer_over_its_resolutions_is_one_sequence() {
        let head = "peer,scene,nx,steps,wall_seconds,u_rms,v_rms,l2,date,load";
        let rows = [
            "A,couette,20,9,2,,,0.004,2026-12-25,0.5",
            "A,couette,40,9,5,,,0.002,2026-12-25,0.5",
            "A,couette,80,9,30,,,0.001,2026-12-25,3.2",
            "B,couette,20,9,1,,,0.01,,",
        ];
        let peers = parse(&format!("{head}\n{}", rows.join("\n"))).unwrap();
        let seqs = sequences(&peers);
        assert_eq!(seqs.len(), 2, "A and B");
        let a = &seqs[0];
        assert_eq!(
            (a.variant.as_str(), a.family.as_str(), a.seq.levels.len()),
            ("A", "peer", 3)
        );
        let note = a.peer.as_ref().unwrap();
        assert_eq!(note.wall_seconds, 30.0);
        assert!(
            note.measured.contains("2026-12-25") && note.measured.contains("upper bound"),
            "{}",
            note.measured
        );
        assert!(
            (a.seq.three.unwrap().order.unwrap() - 1.0).abs() < 1e-12,
            "halving errors: order 1"
        );
    }
}
