//! `sphbench score`: another code's particle field scored by the code that scores our runs.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;

use super::{OutArgs, Stdout};
use crate::driver::Snapshot;
use crate::output::StagedDir;
use crate::particle_field::{self, Columns, Frame, Scales};
use crate::problem::{Case, Termination};
use crate::run::Profiles;
use crate::score::{Checkpoint, Errors};

#[derive(Args, Clone, Debug)]
pub struct ScoreArgs {
    /// The problem the field is a solution of (`sphbench list` shows them).
    #[arg(long)]
    pub scene: String,
    /// Particles per side (across the channel for channels); default: from the point count.
    #[arg(long)]
    pub nx: Option<usize>,
    /// The problem's Reynolds number, within its range.
    #[arg(long, allow_hyphen_values = true)]
    pub re: Option<f64>,
    /// The particles: CSV with a header (x, y, u, v and, for transient problems, t, in the
    /// units of our field.csv), or VTK XML (.vtu). docs/usage.md describes both.
    #[arg(long)]
    pub field: PathBuf,
    /// The time of a file that holds none, in the file's time unit.
    #[arg(long, allow_hyphen_values = true)]
    pub t: Option<f64>,
    /// Column (CSV) or point array (VTU) of x; VTU: `name` or `name[k]` for component k.
    /// Default: x, or the grid's points.
    #[arg(long)]
    pub x_column: Option<String>,
    #[arg(long)]
    pub y_column: Option<String>,
    /// Column or array of u (default u; component 0 of a vector array Vel: 'Vel[0]').
    #[arg(long, default_value = "u")]
    pub u_column: String,
    #[arg(long, default_value = "v")]
    pub v_column: String,
    #[arg(long, default_value = "t")]
    pub t_column: String,
    /// The problem's length L in the file's length unit (a file in metres of a 1 mm box: 1e-3).
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    pub length_unit: f64,
    /// The problem's velocity scale U in the file's velocity unit.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    pub speed_unit: f64,
    /// The problem's time unit (L/U or L²/ν) in the file's time unit.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    pub time_unit: f64,
    #[command(flatten)]
    pub out: OutArgs,
}

/// Fewer points than this cannot carry a linear fit across the box (4 × 4).
const MIN_POINTS: usize = 16;

/// summary.json of a scored field.
#[derive(Serialize)]
struct Summary<'a> {
    command: String,
    scene: &'a str,
    nx: usize,
    /// "given" or "from the point count".
    nx_from: &'static str,
    points: usize,
    field: String,
    scales: [f64; 3],
    interpolation: String,
    reference: &'a str,
    /// The scored time in the problem's time unit (steady: the file's, if any).
    t: Option<f64>,
    errors: Errors,
    checkpoints: Vec<Checkpoint>,
}

pub fn run(a: ScoreArgs) -> Result<()> {
    let problem = crate::problem::lookup(&a.scene)?;
    let scales = Scales {
        length: positive("length-unit", a.length_unit)?,
        speed: positive("speed-unit", a.speed_unit)?,
        time: positive("time-unit", a.time_unit)?,
    };
    let columns = Columns {
        x: a.x_column.clone(),
        y: a.y_column.clone(),
        u: a.u_column.clone(),
        v: a.v_column.clone(),
        t: a.t_column.clone(),
    };
    let t = a.t.map(|t| finite("t", t)).transpose()?;
    let frames = particle_field::read(&a.field, &columns, scales, t)?;
    let first = frames.first().map_or(0, |f| f.x.len());
    let (nx, nx_from) = match a.nx {
        Some(n) => (n, "given"),
        None => (infer_nx(problem, first)?, "from the point count"),
    };
    let case = crate::problem::case(problem, nx, a.re)?;
    let out = a.out.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(crate::output::sanitized(&format!("score-{}", a.scene)))
    });
    let stage = StagedDir::new(&out, a.out.force)?;
    let snaps = snapshots(&case, frames, &a)?;
    let scored = score(&case, &snaps);
    let last = snaps.last().context("the field holds no particles")?;
    let summary = Summary {
        command: std::env::args()
            .map(|w| super::shell_word(&w))
            .collect::<Vec<_>>()
            .join(" "),
        scene: problem.name(),
        nx,
        nx_from,
        points: last.x.len(),
        field: a.field.display().to_string(),
        scales: [scales.length, scales.speed, scales.time],
        interpolation: format!(
            "linear moving least squares, quintic spline at h = dx = L/{nx}, equal volumes"
        ),
        reference: &case.reference.source,
        t: last.t.is_finite().then(|| last.t / case.time_unit),
        errors: scored.errors.clone(),
        checkpoints: scored.checkpoints.clone(),
    };
    write(stage.path(), &summary, &scored.profiles, &case, last)
        .with_context(|| format!("writing {}", out.display()))?;
    let d = stage
        .commit()
        .with_context(|| format!("writing {}", out.display()))?;
    Stdout.line(&format!(
        "{}; written to {}",
        headline(&summary),
        d.display()
    ))
}

fn positive(key: &str, x: f64) -> Result<f64> {
    anyhow::ensure!(
        x.is_finite() && x > 0.0,
        "invalid value for {key}: {x} (a positive number)"
    );
    Ok(x)
}

fn finite(key: &str, x: f64) -> Result<f64> {
    anyhow::ensure!(
        x.is_finite(),
        "invalid value for {key}: {x} (a finite number)"
    );
    Ok(x)
}

/// The resolution whose lattice holds `n` particles, to the nearest whole nx.
fn infer_nx(problem: &dyn crate::problem::Problem, n: usize) -> Result<usize> {
    anyhow::ensure!(
        n >= MIN_POINTS,
        "the field holds {n} points, fewer than {MIN_POINTS} (a linear fit across the box needs 4 x 4)"
    );
    let probe = 40;
    let g = problem.case(probe, problem.reynolds())?.geometry;
    let nx = probe as f64 * (n as f64 / (g.nx * g.ny) as f64).sqrt();
    Ok(nx.round() as usize)
}

/// The frames as snapshots in physical units, checked against the case: enough points
/// inside the fluid domain (periodic axes wrapped), and a time the problem scores.
fn snapshots(case: &Case, frames: Vec<Frame>, a: &ScoreArgs) -> Result<Vec<Snapshot>> {
    let file = a.field.display();
    anyhow::ensure!(
        !frames.is_empty(),
        "{file}: no particles (a header and no rows)"
    );
    let u0 = case.velocity_scale;
    let mut out = Vec::new();
    for f in frames {
        let at = f.t.map_or("".into(), |t| format!(" at t = {t}"));
        let n = f.x.len();
        anyhow::ensure!(
            n >= MIN_POINTS,
            "{file}{at}: {n} points, fewer than {MIN_POINTS}"
        );
        let t = scored_time(case, f.t).with_context(|| format!("{file}{at}"))?;
        let mut s = Snapshot {
            t,
            x: vec![],
            y: vec![],
            u: vec![],
            v: vec![],
            probes: vec![],
        };
        for i in 0..n {
            let [x, y] = place(case, [f.x[i], f.y[i]])
                .with_context(|| format!("{file}, point {i} (line {} of a CSV){at}", i + 2))?;
            s.x.push(x);
            s.y.push(y);
            s.u.push(f.u[i] * u0);
            s.v.push(f.v[i] * u0);
        }
        out.push(s);
    }
    Ok(out)
}

/// The time (seconds) a frame at `t` (time units) is scored at: a checkpoint of a transient
/// problem, or after the start of its steady rule; any time, or none, on a steady problem.
fn scored_time(case: &Case, t: Option<f64>) -> Result<f64> {
    let tu = case.time_unit;
    let Termination::Checkpoints { times, then } = &case.termination else {
        return Ok(t.map_or(f64::NAN, |t| t * tu));
    };
    let t = t.with_context(|| {
        format!(
            "{} is transient, and the field has no time (a t column, or --t)",
            case.problem
        )
    })?;
    let hit = times
        .iter()
        .find(|&&s| (s / tu - t).abs() <= 1e-6 * (s / tu).max(1.0));
    let steady = then.filter(|r| t * tu >= r.t_min).map(|_| t * tu);
    hit.copied().or(steady).with_context(|| {
        let list: Vec<String> = times.iter().map(|s| (s / tu).to_string()).collect();
        let after = then.map_or(String::new(), |r| {
            format!(", or a steady state from {}", r.t_min / tu)
        });
        format!(
            "t = {t} is not a time {} scores ({}{after}, in {})",
            case.problem,
            list.join(", "),
            case.time_unit_name()
        )
    })
}

/// A point (units of L) in metres, wrapped into the box on periodic axes; outside the fluid
/// domain on a walled axis, an error.
fn place(case: &Case, p: [f64; 2]) -> Result<[f64; 2]> {
    let (l, hi, periods) = (case.length, case.geometry.hi(), case.geometry.periods());
    let mut q = [p[0] * l, p[1] * l];
    for k in 0..2 {
        match periods[k] {
            Some(period) => q[k] = q[k].rem_euclid(period),
            None => anyhow::ensure!(
                (-1e-9 * l..=hi[k] + 1e-9 * l).contains(&q[k]),
                "({}, {}) lies outside the fluid domain [0, {}] x [0, {}] in units of L (wall particles? keep the fluid only)",
                p[0], p[1], hi[0] / l, hi[1] / l
            ),
        }
    }
    Ok(q)
}

/// What a field scores: the errors of the last (or only) time, each time's checkpoint on a
/// transient problem, and the last time's profiles.
struct Scored {
    errors: Errors,
    checkpoints: Vec<Checkpoint>,
    profiles: Profiles,
}

/// Transient: each time is a checkpoint, the last one's errors stand. Steady: the centrelines
/// from the mean of the times' interpolated values (a window mean, as our runs are scored;
/// `u_rms_last` from the last time alone), the field norms from the last time.
fn score(case: &Case, snaps: &[Snapshot]) -> Scored {
    let (points, _, n) = crate::run::probes(case);
    let periods = case.geometry.periods();
    let probed: Vec<Snapshot> = snaps
        .iter()
        .map(|s| {
            let particles = [s.x.as_slice(), &s.y, &s.u, &s.v];
            let probes = crate::scattered::sample(&points, particles, case.dx(), periods);
            Snapshot {
                probes,
                ..s.clone()
            }
        })
        .collect();
    let Some(last) = probed.last() else {
        return Scored {
            errors: Errors::default(),
            checkpoints: vec![],
            profiles: Profiles::default(),
        };
    };
    // A steady file without a time is scored against the exact field's steady limit.
    let t = if last.t.is_finite() {
        last.t
    } else {
        1e3 * case.time_unit
    };
    let last = Snapshot { t, ..last.clone() };
    let mut mean = vec![[0.0; 2]; points.len()];
    for s in &probed {
        for (m, p) in mean.iter_mut().zip(&s.probes) {
            (m[0], m[1]) = (
                m[0] + p[0] / probed.len() as f64,
                m[1] + p[1] / probed.len() as f64,
            );
        }
    }
    let transient = matches!(case.termination, Termination::Checkpoints { .. });
    let probes = if transient { &last.probes } else { &mean };
    let (mut errors, u_line, v_line) = crate::score::instant(case, &probes[..n], &last);
    let checkpoints: Vec<Checkpoint> = match transient {
        true => probed
            .iter()
            .map(|s| crate::score::checkpoint(case, s, n, &[]))
            .collect(),
        false => vec![],
    };
    if let Some(c) = checkpoints.last() {
        (errors.field_l2, errors.field_linf) = (Some(c.l2), Some(c.linf));
        (errors.u_rms, errors.v_rms) = (c.u_rms, c.v_rms);
    } else {
        let (u, v) = crate::score::line_rows(
            &case.reference.lines,
            &last.probes[..n],
            case.velocity_scale,
        );
        (errors.u_rms_last, errors.v_rms_last) = (
            crate::metrics::profile_rms(&u),
            crate::metrics::profile_rms(&v),
        );
    }
    let u0 = case.velocity_scale;
    let dense = |k0: usize, c: usize| {
        (0..=128)
            .map(|k| (k as f64 / 128.0, probes[k0 + k][c] / u0))
            .collect()
    };
    let (u_ref_dense, v_ref_dense) = crate::run::reference_dense(case, t);
    let marks = |l: &[crate::reference::ghia::RefPoint]| l.iter().map(|p| (p.s, p.value)).collect();
    let second = case.reference.secondary.as_ref();
    let profiles = Profiles {
        u_dense: dense(n, 0),
        v_dense: dense(n + 129, 1),
        u_line,
        v_line,
        u_ref_dense,
        v_ref_dense,
        u_marks: second.map(|g| marks(&g.u)).unwrap_or_default(),
        v_marks: second.map(|g| marks(&g.v)).unwrap_or_default(),
    };
    Scored {
        errors,
        checkpoints,
        profiles,
    }
}

fn write(
    dir: &std::path::Path,
    s: &Summary,
    pr: &Profiles,
    case: &Case,
    last: &Snapshot,
) -> Result<()> {
    use crate::report::{run_output, svg};
    let json = serde_json::to_string_pretty(s)?;
    std::fs::write(dir.join("summary.json"), json + "\n")?;
    std::fs::write(
        dir.join("centerline_u.csv"),
        run_output::profile_csv(&pr.u_line, "y", "u"),
    )?;
    std::fs::write(
        dir.join("centerline_v.csv"),
        run_output::profile_csv(&pr.v_line, "x", "v"),
    )?;
    let title = format!("{} / scored field / nx = {}", s.scene, s.nx);
    let sph = "the field, interpolated (129 points)";
    run_output::centerlines_svg(
        &dir.join("centerlines.svg"),
        &title,
        pr,
        &case.reference.label,
        sph,
    )?;
    let (l, u0) = (case.length, case.velocity_scale);
    let arrows: Vec<[f64; 4]> = (0..last.x.len())
        .map(|i| [last.x[i] / l, last.y[i] / l, last.u[i] / u0, last.v[i] / u0])
        .collect();
    svg::speed_map(
        &dir.join("speed.svg"),
        &format!("speed |u|/U, {title}"),
        &arrows,
        1.0 / s.nx as f64,
    )?;
    Ok(())
}

/// The errors on one line, as `run` prints them.
fn headline(s: &Summary) -> String {
    let f = |x: Option<f64>| x.map_or("n/a".into(), |v| format!("{v:.4e}"));
    let e = &s.errors;
    let mut line = format!(
        "{} nx={} ({}, {} points): field L2 {} Linf {}; centrelines u {} v {}",
        s.scene,
        s.nx,
        s.nx_from,
        s.points,
        f(e.field_l2),
        f(e.field_linf),
        f(e.u_rms),
        f(e.v_rms)
    );
    if e.u_rms_ghia.is_some() {
        line.push_str(&format!(
            " (Ghia: u {} v {})",
            f(e.u_rms_ghia),
            f(e.v_rms_ghia)
        ));
    }
    for c in &s.checkpoints {
        line.push_str(&format!(
            "; at t = {}: L2 {:.4e} Linf {:.4e}",
            c.t, c.l2, c.linf
        ));
    }
    line
}
