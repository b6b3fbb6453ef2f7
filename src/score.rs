//! Scores of a finished run against its case's reference: centreline errors from the
//! window of probe samples (mean, last snapshot, spread), errors over the particles against
//! an exact field, the decay rate of the kinetic energy, and whether the flow is degenerate.

use serde::{Deserialize, Serialize};

use crate::driver::{Sample, Snapshot, Window};
use crate::metrics::{profile_rms, ProfileRow};
use crate::problem::{Case, Lines};
use crate::reference::ghia::RefPoint;

/// Error norms of a steady (or fixed-time) run, each relative to the case's velocity scale.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Errors {
    /// RMS over all fluid particles of |v − v_exact| / U, where an exact field exists.
    pub field_rms: Option<f64>,
    /// The field norms a convergence verdict rests on, over every fluid particle at the
    /// problem's last scored time (the steady state, or the last checkpoint): RMS and max of
    /// |v − v_exact|, divided by the exact field's scale.
    #[serde(default)]
    pub field_l2: Option<f64>,
    #[serde(default)]
    pub field_linf: Option<f64>,
    /// RMS of (u − u_ref) on x = ½L and (v − v_ref) on y = ½L over the reference's interior
    /// points, from the window mean of the probes, against the primary reference.
    pub u_rms: Option<f64>,
    pub v_rms: Option<f64>,
    /// The same against Ghia et al. 1982 where they tabulate the case's Re.
    pub u_rms_ghia: Option<f64>,
    pub v_rms_ghia: Option<f64>,
    /// The same from the last snapshot alone (no averaging).
    pub u_rms_last: Option<f64>,
    pub v_rms_last: Option<f64>,
    /// RMS over the scored points of the standard deviation of the snapshots in the window.
    pub u_spread: Option<f64>,
    pub v_spread: Option<f64>,
    /// RMS over the scored points of the batch-means standard error of the window mean: the
    /// uncertainty of `u_rms`/`v_rms` from the sampling noise.
    pub u_sem: Option<f64>,
    pub v_sem: Option<f64>,
}

/// Scores at one time of a transient case.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Time in the case's time unit.
    pub t: f64,
    /// RMS and max over the particles of |v − v_exact(t)|, divided by the exact field's scale.
    pub l2: f64,
    pub linf: f64,
    /// Centreline RMS errors (instantaneous), divided by the same scale.
    pub u_rms: Option<f64>,
    pub v_rms: Option<f64>,
    /// Kinetic energy per unit mass, SPH and exact at the particles.
    pub ke: f64,
    pub ke_exact: f64,
    /// Decay rate of the kinetic energy fitted over (0, t] (1/time unit), exact, and the
    /// relative error (fit − exact)/exact, where the case has an exact rate.
    pub decay_rate: Option<f64>,
    pub decay_rate_exact: Option<f64>,
    pub decay_rate_error: Option<f64>,
}

/// Profile rows of one centreline: probe values against reference values.
pub fn rows(pts: &[RefPoint], vals: &[[f64; 2]], c: usize, u0: f64) -> Vec<ProfileRow> {
    pts.iter()
        .zip(vals)
        .map(|(p, w)| ProfileRow {
            s: p.s,
            value: w[c] / u0,
            reference: Some(p.value),
            in_norm: p.in_norm,
        })
        .collect()
}

/// u-line and v-line rows of probe values (the first `lines.u.len()` probes are the u line).
pub fn line_rows(lines: &Lines, vals: &[[f64; 2]], u0: f64) -> (Vec<ProfileRow>, Vec<ProfileRow>) {
    let (mu, mv) = vals.split_at(lines.u.len());
    (rows(&lines.u, mu, 0, u0), rows(&lines.v, mv, 1, u0))
}

/// The reference lines of a case at time t: the tabulated ones, or the exact field's.
pub fn lines_at(case: &Case, t: f64) -> Lines {
    let lines = &case.reference.lines;
    let Some(ex) = &case.reference.exact else {
        return lines.clone();
    };
    let (l, u0) = (case.length, case.velocity_scale);
    let hi = case.geometry.hi();
    let at = |pts: &[RefPoint], c: usize| -> Vec<RefPoint> {
        pts.iter()
            .map(|p| {
                let (x, y) = if c == 0 {
                    (0.5 * hi[0], p.s * l)
                } else {
                    (p.s * hi[0], 0.5 * l)
                };
                RefPoint {
                    value: (ex.velocity)(x, y, t)[c] / u0,
                    ..*p
                }
            })
            .collect()
    };
    Lines {
        u: at(&lines.u, 0),
        v: at(&lines.v, 1),
    }
}

/// Scores of one snapshot: the centrelines from `probes` (the reference lines' points, u line
/// first) against the primary reference and Ghia's, and the field against the exact one.
pub fn instant(
    case: &Case,
    probes: &[[f64; 2]],
    snap: &Snapshot,
) -> (Errors, Vec<ProfileRow>, Vec<ProfileRow>) {
    let u0 = case.velocity_scale;
    let (u_line, v_line) = line_rows(&lines_at(case, snap.t), probes, u0);
    let mut e = Errors {
        u_rms: profile_rms(&u_line),
        v_rms: profile_rms(&v_line),
        ..Default::default()
    };
    if let Some(g) = &case.reference.secondary {
        let (gu, gv) = line_rows(g, probes, u0);
        e.u_rms_ghia = profile_rms(&gu);
        e.v_rms_ghia = profile_rms(&gv);
    }
    if case.reference.exact.is_some() {
        let (l2, linf) = field_errors(case, snap);
        let scale = field_scale(case, snap.t);
        e.field_rms = Some(l2 / u0);
        (e.field_l2, e.field_linf) = (Some(l2 / scale), Some(linf / scale));
    }
    (e, u_line, v_line)
}

/// Steady-state scores from the probe window and the final particles.
pub fn steady(
    case: &Case,
    window: &Window,
    snap: &Snapshot,
    n_lines: usize,
) -> (Errors, Vec<ProfileRow>, Vec<ProfileRow>) {
    let u0 = case.velocity_scale;
    let lines = lines_at(case, snap.t);
    let (mut e, u_line, v_line) = instant(case, &window.mean[..n_lines], snap);
    let (u_last, v_last) = line_rows(&lines, &window.last[..n_lines], u0);
    (e.u_rms_last, e.v_rms_last) = (profile_rms(&u_last), profile_rms(&v_last));
    let spread = |pts: &[RefPoint], s: &[[f64; 2]], c: usize| {
        let d: Vec<f64> = pts
            .iter()
            .zip(s)
            .filter(|(p, _)| p.in_norm)
            .map(|(_, v)| v[c] / u0)
            .collect();
        (!d.is_empty()).then(|| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt())
    };
    let (su, sv) = window.spread[..n_lines].split_at(lines.u.len());
    e.u_spread = spread(&lines.u, su, 0);
    e.v_spread = spread(&lines.v, sv, 1);
    let (eu, ev) = window.sem[..n_lines].split_at(lines.u.len());
    e.u_sem = spread(&lines.u, eu, 0);
    e.v_sem = spread(&lines.v, ev, 1);
    (e, u_line, v_line)
}

fn field_scale(case: &Case, t: f64) -> f64 {
    case.reference
        .exact
        .as_ref()
        .map(|e| (e.scale)(t))
        .unwrap_or(case.velocity_scale)
}

/// (RMS, max) over the particles of |v − v_exact(t)|, in m/s.
pub fn field_errors(case: &Case, s: &Snapshot) -> (f64, f64) {
    let Some(ex) = &case.reference.exact else {
        return (f64::NAN, f64::NAN);
    };
    let (mut sq, mut mx) = (0.0f64, 0.0f64);
    for i in 0..s.x.len() {
        let e = (ex.velocity)(s.x[i], s.y[i], s.t);
        let d2 = (s.u[i] - e[0]).powi(2) + (s.v[i] - e[1]).powi(2);
        sq += d2;
        mx = mx.max(d2);
    }
    ((sq / s.x.len() as f64).sqrt(), mx.sqrt())
}

/// Least-squares slope of ln KE against t over the series samples with 0 < t ≤ t_end.
pub fn decay_rate(series: &[Sample], t_end: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = series
        .iter()
        .filter(|s| s.t > 0.0 && s.t <= t_end * (1.0 + 1e-12) && s.ke > 0.0)
        .map(|s| (s.t, s.ke.ln()))
        .collect();
    crate::metrics::slope(&pts)
}

/// Scores of a transient case at one snapshot.
pub fn checkpoint(case: &Case, s: &Snapshot, n_lines: usize, series: &[Sample]) -> Checkpoint {
    let tu = case.time_unit;
    let scale = field_scale(case, s.t);
    let (l2, linf) = field_errors(case, s);
    let (l2, linf) = (l2 / scale, linf / scale);
    let lines = lines_at(case, s.t);
    // Lines in units of U, then divided by max |v_exact(t)| / U like the field errors.
    let (ul, vl) = line_rows(&lines, &s.probes[..n_lines], case.velocity_scale);
    let rel = scale / case.velocity_scale;
    let ke = 0.5
        * (0..s.x.len())
            .map(|i| s.u[i] * s.u[i] + s.v[i] * s.v[i])
            .sum::<f64>()
        / s.x.len() as f64;
    let ke_exact = case.reference.exact.as_ref().map_or(f64::NAN, |ex| {
        0.5 * (0..s.x.len())
            .map(|i| {
                let e = (ex.velocity)(s.x[i], s.y[i], s.t);
                e[0] * e[0] + e[1] * e[1]
            })
            .sum::<f64>()
            / s.x.len() as f64
    });
    let exact_rate = case
        .reference
        .exact
        .as_ref()
        .and_then(|e| e.energy_decay_rate);
    let rate = exact_rate.and(decay_rate(series, s.t)).map(|r| r * tu);
    let exact = exact_rate.map(|r| r * tu);
    Checkpoint {
        t: s.t / tu,
        l2,
        linf,
        u_rms: profile_rms(&ul).map(|e| e / rel),
        v_rms: profile_rms(&vl).map(|e| e / rel),
        ke,
        ke_exact,
        decay_rate: rate,
        decay_rate_exact: exact,
        decay_rate_error: rate.zip(exact).map(|(r, e)| (r - e) / e),
    }
}

/// A steady flow counts as degenerate when a centreline profile carries less than a quarter
/// of the reference's RMS velocity (a fluid at rest scores the reference's own RMS, the
/// paper's P = c²ρ cavities did): the reason, or `None`.
pub fn degenerate(u_line: &[ProfileRow], v_line: &[ProfileRow]) -> Option<String> {
    let rms = |rows: &[ProfileRow], f: &dyn Fn(&ProfileRow) -> f64| {
        let v: Vec<f64> = rows.iter().filter(|r| r.in_norm).map(f).collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    for (name, rows) in [("u", u_line), ("v", v_line)] {
        let (sph, reference) = (
            rms(rows, &|r| r.value),
            rms(rows, &|r| r.reference.unwrap_or(0.0)),
        );
        if reference > 0.0 && sph < 0.25 * reference {
            return Some(format!(
                "the {name} centreline carries {:.0} % of the reference's RMS velocity (a fluid at rest)",
                100.0 * sph / reference
            ));
        }
    }
    None
}
