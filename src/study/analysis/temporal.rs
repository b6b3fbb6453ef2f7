//! Temporal order from a fixed-step study: the same run at Δt, Δt/2, Δt/4 per integrator.
//! The order is read from the differences of the errors, p = log₂((E₁ − E₂)/(E₂ − E₃)),
//! in which the spatial error cancels; it is an order only where the differences have one
//! sign and shrink by at least [`SHRINK`] per halving (an order above 0.5).

use super::verdicts::usable;
use crate::study::store::Record;

/// The smallest ratio of successive differences read as convergence in Δt.
pub const SHRINK: f64 = 1.4;

/// One integrator's runs at Δt, Δt/2, Δt/4.
#[derive(Clone, Debug)]
pub struct TemporalRow {
    pub integrator: String,
    pub nx: usize,
    /// By decreasing Δt: the L2 error of a usable run, else its status.
    pub errors: Vec<Result<f64, String>>,
    /// log₂|(E₁ − E₂)/(E₂ − E₃)| over three usable runs, whatever the differences do.
    pub raw_order: Option<f64>,
    /// The same where the differences have one sign and shrink by [`SHRINK`] or more.
    pub order: Option<f64>,
}

/// The label of a temporal member `label@dt/k`: the integrator, and the viscous step where
/// it is implicit.
fn label(r: &Record) -> &str {
    r.member.split('@').next().unwrap_or(&r.integrator)
}

/// The rows of one temporal family (`temporal`, `temporal-no-tvf`, `temporal-implicit`),
/// one per member label (`study::matrix::temporal`), in plan order.
pub fn temporal(rows: &[Record], family: &str) -> Vec<TemporalRow> {
    let runs: Vec<&Record> = rows.iter().filter(|r| r.family == family).collect();
    let mut integrators: Vec<&str> = Vec::new();
    for r in &runs {
        if !integrators.contains(&label(r)) {
            integrators.push(label(r));
        }
    }
    integrators
        .into_iter()
        .map(|i| {
            let mut these: Vec<&&Record> = runs.iter().filter(|r| label(r) == i).collect();
            these.sort_by(|a, b| b.dt.unwrap_or(0.0).total_cmp(&a.dt.unwrap_or(0.0)));
            let errors: Vec<Result<f64, String>> = these
                .iter()
                .map(|r| r.l2.filter(|_| usable(r)).ok_or_else(|| r.status.clone()))
                .collect();
            let (raw_order, order) = match errors.as_slice() {
                [Ok(a), Ok(b), Ok(c)] => orders(*a, *b, *c),
                _ => (None, None),
            };
            TemporalRow {
                integrator: i.to_string(),
                nx: these.first().map_or(0, |r| r.nx),
                errors,
                raw_order,
                order,
            }
        })
        .collect()
}

/// (raw order, order) from three errors at Δt, Δt/2, Δt/4.
pub fn orders(a: f64, b: f64, c: f64) -> (Option<f64>, Option<f64>) {
    let (d1, d2) = (a - b, b - c);
    if d2 == 0.0 {
        return (None, None);
    }
    let raw = (d1 / d2).abs().log2();
    (
        Some(raw),
        (d1 * d2 > 0.0 && (d1 / d2).abs() >= SHRINK).then_some(raw),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Second order from differences that quarter; none from a plateau that grows or a
    /// sign change.
    #[test]
    fn orders_need_shrinking_differences_of_one_sign() {
        let (raw, p) = orders(0.66, 0.54, 0.51);
        assert!((p.unwrap() - 2.0).abs() < 1e-9 && raw == p);
        assert_eq!(orders(0.30, 0.35, 0.40).1, None);
        assert_eq!(orders(0.30, 0.20, 0.25).1, None);
        assert_eq!(orders(0.3, 0.3, 0.3), (None, None));
    }
}
