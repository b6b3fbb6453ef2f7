//! Whether the particle state is steady over a scored span, not only the probes: a linear
//! trend of each monitored quantity, fitted over the span, against its noise. A quantity
//! drifts when its change over the span exceeds all of
//! - twice the standard error of that change (batch means of `BATCHES` consecutive
//!   batches, so that correlated samples do not understate it),
//! - twice the residual scatter about the trend (its own fluctuation), and
//! - a floor that makes it matter: a tenth of the quantity's soft bound (the drift would
//!   take it across the bound in ten spans), or 1 % of the kinetic energy.
//!
//! docs/physics.md ("Drift") gives the measurements behind the floors.

use serde::{Deserialize, Serialize};

use crate::monitor::Sample;

/// Batches of the standard error of the trend.
const BATCHES: usize = 8;

/// The fitted trend of one quantity over the scored span.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Trend {
    pub quantity: String,
    /// Mean over the span, and the fitted change from its start to its end.
    pub mean: f64,
    pub change: f64,
    /// The change per time unit.
    pub rate: f64,
    /// Standard error of the change, residual scatter, and the floor.
    pub se: f64,
    pub scatter: f64,
    pub floor: f64,
    pub drifting: bool,
}

/// The quantities watched, how to read each from a sample, and its floor (given the
/// density soft bound and the mean kinetic energy).
fn quantities(density_bound: f64) -> [(&'static str, fn(&Sample) -> f64, Floor); 7] {
    [
        ("kinetic_energy", |s| s.ke, Floor::Relative(0.01)),
        (
            "density_dev",
            |s| s.density_dev,
            Floor::Absolute(0.1 * density_bound),
        ),
        (
            "density_rms",
            |s| s.density_rms,
            Floor::Absolute(0.1 * density_bound),
        ),
        ("kernel_sum_dev", |s| s.kernel_sum, Floor::Absolute(0.005)),
        ("min_pair_over_dx", |s| s.min_pair, Floor::Absolute(0.05)),
        ("mean_nn_over_dx", |s| s.mean_nn, Floor::Absolute(0.01)),
        ("close_fraction", |s| s.close, Floor::Absolute(0.001)),
    ]
}

#[derive(Clone, Copy)]
enum Floor {
    Absolute(f64),
    /// A fraction of the mean's magnitude.
    Relative(f64),
}

/// The trends of every watched quantity over the samples with `from ≤ t ≤ to` (seconds);
/// empty when the span holds fewer than 2·`BATCHES` samples.
pub fn trends(
    series: &[Sample],
    from: f64,
    to: f64,
    time_unit: f64,
    density_bound: f64,
) -> Vec<Trend> {
    let span: Vec<&Sample> = series.iter().filter(|s| s.t >= from && s.t <= to).collect();
    if span.len() < 2 * BATCHES {
        return Vec::new();
    }
    quantities(density_bound)
        .iter()
        .filter_map(|(name, get, floor)| {
            let pts: Vec<(f64, f64)> = span.iter().map(|s| (s.t / time_unit, get(s))).collect();
            trend(name, &pts, *floor)
        })
        .collect()
}

/// The trend of (t, q) points (t in time units).
fn trend(name: &str, pts: &[(f64, f64)], floor: Floor) -> Option<Trend> {
    if pts.iter().any(|p| !p.1.is_finite()) {
        return None;
    }
    let (a, b) = crate::metrics::fit_line(pts)?;
    let n = pts.len();
    let t_span = pts[n - 1].0 - pts[0].0;
    let mean = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let resid: Vec<f64> = pts.iter().map(|p| p.1 - (a + b * p.0)).collect();
    let scatter = (resid.iter().map(|r| r * r).sum::<f64>() / (n - 2).max(1) as f64).sqrt();
    // Slope of the batch means and its standard error.
    let per = n / BATCHES;
    let bm: Vec<(f64, f64)> = (0..BATCHES)
        .map(|k| {
            let b = &pts[k * per..(k + 1) * per];
            let m = |f: fn(&(f64, f64)) -> f64| b.iter().map(f).sum::<f64>() / per as f64;
            (m(|p| p.0), m(|p| p.1))
        })
        .collect();
    let (ba, bb) = crate::metrics::fit_line(&bm)?;
    let btm = bm.iter().map(|p| p.0).sum::<f64>() / BATCHES as f64;
    let sxx: f64 = bm.iter().map(|p| (p.0 - btm).powi(2)).sum();
    let ss: f64 = bm.iter().map(|p| (p.1 - (ba + bb * p.0)).powi(2)).sum();
    let se_b = (ss / (BATCHES - 2) as f64 / sxx).sqrt();
    let floor = match floor {
        Floor::Absolute(x) => x,
        Floor::Relative(f) => f * mean.abs(),
    };
    let change = b * t_span;
    let se = se_b * t_span;
    Some(Trend {
        quantity: name.to_string(),
        mean,
        change,
        rate: b,
        se,
        scatter,
        floor,
        drifting: change.abs() > (2.0 * se).max(2.0 * scatter).max(floor),
    })
}

/// One line on the drifting quantities of `trends`, or None when none drifts.
pub fn describe(trends: &[Trend], unit: &str) -> Option<String> {
    let d: Vec<String> = trends
        .iter()
        .filter(|t| t.drifting)
        .map(|t| {
            format!(
                "{} {:+.3e} per {unit} ({:+.3e} over the scored span, noise {:.1e}, floor {:.1e})",
                t.quantity,
                t.rate,
                t.change,
                (2.0 * t.se).max(2.0 * t.scatter),
                t.floor
            )
        })
        .collect();
    (!d.is_empty()).then(|| format!("drifting: {}", d.join("; ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        (0..100).map(|k| (k as f64 * 0.24, f(k as f64))).collect()
    }

    /// A steady noisy quantity does not drift; the same noise on a trend beyond the floor
    /// does; a trend below the floor does not; nor one inside its own scatter.
    #[test]
    fn a_trend_drifts_only_beyond_its_noise_and_floor() {
        let noise = |k: f64| 1e-3 * (k * 2.3).sin();
        let flat = trend("q", &pts(|k| 0.03 + noise(k)), Floor::Absolute(0.005)).unwrap();
        assert!(!flat.drifting, "{flat:?}");
        let rising = trend(
            "q",
            &pts(|k| 0.03 + 2e-4 * k + noise(k)),
            Floor::Absolute(0.005),
        )
        .unwrap();
        assert!(
            rising.drifting && (rising.change - 0.0198).abs() < 1e-3,
            "{rising:?}"
        );
        let small = trend("q", &pts(|k| 0.03 + 2e-5 * k), Floor::Absolute(0.005)).unwrap();
        assert!(!small.drifting, "below the floor: {small:?}");
        let loud = trend(
            "q",
            &pts(|k| 0.03 + 1e-4 * k + 0.05 * (k * 2.3).sin()),
            Floor::Absolute(0.0),
        )
        .unwrap();
        assert!(!loud.drifting, "inside its scatter: {loud:?}");
        let ke = trend(
            "ke",
            &pts(|k| 3.3e-6 * (1.0 - 1.3e-4 * k)),
            Floor::Relative(0.01),
        )
        .unwrap();
        assert!(ke.drifting, "{ke:?}");
        assert!(describe(&[ke.clone()], "L/U")
            .unwrap()
            .starts_with("drifting: ke"));
        assert!(describe(&[flat], "L/U").is_none());
    }
}
