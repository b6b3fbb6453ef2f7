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

/// The order of a scheme's departure from a reference scheme at the same steps: from the
/// differences D_k = E_k − E_ref,k at Δt, Δt/2, Δt/4, p = log₂(D₁/D₂) and log₂(D₂/D₃), where
/// the D have one sign. Both schemes tend to the same limit, so D is the departure's own time
/// error (the implicit viscous step against the explicit one, with the rest of the step the
/// same), however small it is beside the reference's.
pub fn departure_orders(row: &TemporalRow, reference: &TemporalRow) -> Option<[f64; 2]> {
    let pairs: Vec<f64> = row
        .errors
        .iter()
        .zip(&reference.errors)
        .map(|(a, b)| match (a, b) {
            (Ok(a), Ok(b)) => Some(a - b),
            _ => None,
        })
        .collect::<Option<Vec<f64>>>()?;
    let [d1, d2, d3] = pairs.as_slice() else {
        return None;
    };
    let one_sign = (d1 * d2 > 0.0) && (d2 * d3 > 0.0);
    one_sign.then(|| [(d1 / d2).log2(), (d2 / d3).log2()])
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

    /// A departure that halves with Δt is first order, whatever the reference's own error;
    /// one that changes sign has no order.
    #[test]
    fn departure_orders_read_the_difference_of_two_schemes() {
        let row = |e: [f64; 3]| TemporalRow {
            integrator: "x".into(),
            nx: 30,
            errors: e.iter().map(|&x| Ok(x)).collect(),
            raw_order: None,
            order: None,
        };
        let reference = row([0.50, 0.53, 0.54]);
        let p = departure_orders(&row([0.54, 0.55, 0.55]), &reference).unwrap();
        assert!(
            (p[0] - 1.0).abs() < 1e-9 && (p[1] - 1.0).abs() < 1e-9,
            "{p:?}"
        );
        assert!(departure_orders(&row([0.54, 0.52, 0.545]), &reference).is_none());
    }
}
