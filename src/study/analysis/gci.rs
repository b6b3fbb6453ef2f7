//! Three-grid verification statistics (Roache 1998, *Verification and Validation in
//! Computational Science and Engineering*, ch. 5; ASME V&V 20-2009, §2.4), applied to an
//! error norm E(Δx) measured against an exact or reference solution at resolutions nx.
//!
//! With grid ratio r = 2 and E₁, E₂, E₃ on the fine, medium and coarse grids:
//!   R = (E₁ − E₂)/(E₂ − E₃)           convergence ratio: 0 < R < 1 monotone,
//!                                       R < 0 oscillating, R ≥ 1 not converging;
//!   p = ln((E₃ − E₂)/(E₂ − E₁)) / ln r  observed order of approach to the limit E∞;
//!   E∞ = E₁ + (E₁ − E₂)/(r^p − 1)       Richardson extrapolation: the error left at Δx → 0,
//!                                       zero when the scheme converges to the solution,
//!                                       the floor when it saturates;
//!   GCI₁₂ = F_s |E₂ − E₁| / (r^p − 1), GCI₂₃ likewise, F_s = 1.25 (three grids);
//!   GCI₂₃ / (r^p GCI₁₂) ≈ 1             in the asymptotic range.
//! The GCI here is absolute (in the error's own unit, % of U), because E∞ may be zero.

/// One resolution of a sequence: its error and the standard error of that error (zero
/// when the run has none, as for a transient problem scored at one time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    pub nx: usize,
    pub error: f64,
    pub se: f64,
}

/// The safety factor of a three-grid study.
pub const SAFETY: f64 = 1.25;

/// The smallest fall in error that counts as falling: the combined standard error of the
/// two levels, and never less than 0.01 % of U (below which the scored errors are noise).
pub const FALL_FLOOR: f64 = 1e-4;

/// How the error behaves over the finest three grids of ratio 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Behaviour {
    /// 0 < R < 1: the statistics below apply.
    Monotone,
    /// R < 0: the error goes down and up; no order is fitted.
    Oscillating,
    /// R ≥ 1: the error falls no slower on the finer pair; no order is fitted.
    NotConverging,
}

/// The three-grid statistics of the finest triple nx, 2nx, 4nx.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThreeGrid {
    /// The coarse, medium and fine resolutions.
    pub nx: [usize; 3],
    pub ratio: f64,
    pub behaviour: Behaviour,
    /// Observed order, Richardson limit, fine and coarse GCI and the asymptotic ratio;
    /// `None` unless the behaviour is monotone.
    pub order: Option<f64>,
    pub extrapolated: Option<f64>,
    pub gci_fine: Option<f64>,
    pub gci_coarse: Option<f64>,
    pub asymptotic: Option<f64>,
}

impl ThreeGrid {
    /// Whether the sequence approaches a floor rather than the solution: its Richardson
    /// limit is more than half its finest error.
    pub fn floored(&self, fine_error: f64) -> bool {
        self.extrapolated.is_some_and(|e| e > 0.5 * fine_error)
    }
}

/// Everything a report prints about one sequence of resolutions.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    /// The levels by increasing nx.
    pub levels: Vec<Level>,
    /// The order of each consecutive pair, ln(E_c/E_f)/ln(nx_f/nx_c).
    pub pair_orders: Vec<Option<f64>>,
    pub three: Option<ThreeGrid>,
    /// The coarser nx of the first pair whose error falls by less than its standard error
    /// (or rises): from there on the error has stopped falling.
    pub saturated_from: Option<usize>,
    /// Whether the errors fall at every step.
    pub monotone: bool,
}

/// The statistics of `levels` (any order; one level per nx).
pub fn analyse(levels: &[Level]) -> Sequence {
    let mut levels = levels.to_vec();
    levels.sort_by_key(|l| l.nx);
    levels.dedup_by_key(|l| l.nx);
    let pairs: Vec<(&Level, &Level)> = levels.iter().zip(levels.iter().skip(1)).collect();
    let pair_orders = pairs.iter().map(|(c, f)| pair_order(c, f)).collect();
    let saturated_from = pairs
        .iter()
        .find(|(c, f)| c.error - f.error <= fall_threshold(c, f))
        .map(|(c, _)| c.nx);
    let monotone = pairs.iter().all(|(c, f)| f.error < c.error);
    let three = finest_triple(&levels).map(|t| three_grid(t[0], t[1], t[2]));
    Sequence {
        levels,
        pair_orders,
        three,
        saturated_from,
        monotone,
    }
}

/// The fall in error that a pair must beat to count as falling.
fn fall_threshold(c: &Level, f: &Level) -> f64 {
    c.se.hypot(f.se).max(FALL_FLOOR)
}

fn pair_order(c: &Level, f: &Level) -> Option<f64> {
    (c.error > 0.0 && f.error > 0.0)
        .then(|| (c.error / f.error).ln() / (f.nx as f64 / c.nx as f64).ln())
}

/// The finest three levels with nx, 2nx, 4nx.
fn finest_triple(levels: &[Level]) -> Option<[Level; 3]> {
    let at = |nx: usize| levels.iter().find(|l| l.nx == nx).copied();
    levels
        .iter()
        .rev()
        .find_map(|f| Some([at(f.nx / 4)?, at(f.nx / 2)?, *f]).filter(|_| f.nx % 4 == 0))
}

/// The statistics of a coarse, medium and fine triple of ratio 2.
pub fn three_grid(coarse: Level, medium: Level, fine: Level) -> ThreeGrid {
    let r = medium.nx as f64 / coarse.nx as f64;
    let (d_fine, d_coarse) = (fine.error - medium.error, medium.error - coarse.error);
    let ratio = d_fine / d_coarse;
    let behaviour = if ratio > 0.0 && ratio < 1.0 {
        Behaviour::Monotone
    } else if ratio < 0.0 {
        Behaviour::Oscillating
    } else {
        Behaviour::NotConverging
    };
    let mut out = ThreeGrid {
        nx: [coarse.nx, medium.nx, fine.nx],
        ratio,
        behaviour,
        order: None,
        extrapolated: None,
        gci_fine: None,
        gci_coarse: None,
        asymptotic: None,
    };
    if behaviour == Behaviour::Monotone {
        let p = (d_coarse / d_fine).ln() / r.ln();
        let rp = r.powf(p);
        let gci_fine = SAFETY * d_fine.abs() / (rp - 1.0);
        let gci_coarse = SAFETY * d_coarse.abs() / (rp - 1.0);
        out.order = Some(p);
        out.extrapolated = Some(fine.error + d_fine / (rp - 1.0));
        out.gci_fine = Some(gci_fine);
        out.gci_coarse = Some(gci_coarse);
        out.asymptotic = Some(gci_coarse / (rp * gci_fine));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn levels(f: impl Fn(f64) -> f64, nxs: &[usize]) -> Vec<Level> {
        nxs.iter()
            .map(|&nx| Level {
                nx,
                error: f(1.0 / nx as f64),
                se: 0.0,
            })
            .collect()
    }

    /// E = C Δx²: order 2, limit 0, asymptotic ratio 1, GCI₁₂ = 1.25 (E₂ − E₁)/3.
    #[test]
    fn a_second_order_sequence_is_recognised() {
        let s = analyse(&levels(|h| 4.0 * h * h, &[20, 40, 80, 160]));
        let t = s.three.unwrap();
        assert_eq!(t.nx, [40, 80, 160]);
        assert_eq!(t.behaviour, Behaviour::Monotone);
        assert!((t.order.unwrap() - 2.0).abs() < 1e-9);
        assert!(t.extrapolated.unwrap().abs() < 1e-12);
        assert!(!t.floored(4.0 / 160f64.powi(2)));
        assert!((t.asymptotic.unwrap() - 1.0).abs() < 1e-9);
        let (e1, e2) = (4.0 / 160f64.powi(2), 4.0 / 80f64.powi(2));
        assert!((t.gci_fine.unwrap() - 1.25 * (e2 - e1) / 3.0).abs() < 1e-15);
        assert!(s
            .pair_orders
            .iter()
            .all(|p| (p.unwrap() - 2.0).abs() < 1e-9));
        assert_eq!(s.saturated_from, None);
        assert!(s.monotone);
    }

    /// E = E∞ + C Δx: the limit is the floor, and the pair orders fall below 1 although
    /// the approach to the floor is first order.
    #[test]
    fn a_floor_is_extrapolated_not_fitted_away() {
        let s = analyse(&levels(|h| 0.002 + 0.1 * h, &[20, 40, 80]));
        let t = s.three.unwrap();
        assert!((t.order.unwrap() - 1.0).abs() < 1e-9);
        assert!((t.extrapolated.unwrap() - 0.002).abs() < 1e-12);
        assert!(t.floored(0.002 + 0.1 / 80.0));
        assert!(s.pair_orders.iter().all(|p| p.unwrap() < 0.9));
    }

    /// A fall smaller than the combined standard error is saturation; a rise is not
    /// converging and gets no order.
    #[test]
    fn saturation_and_rises_are_named() {
        let l = |nx, error, se| Level { nx, error, se };
        let s = analyse(&[l(20, 0.01, 1e-4), l(40, 0.004, 1e-4), l(80, 0.0039, 2e-4)]);
        assert_eq!(s.saturated_from, Some(40));
        let s = analyse(&[l(25, 0.029, 0.0), l(50, 0.012, 0.0), l(100, 0.015, 0.0)]);
        assert!(!s.monotone);
        assert_eq!(s.saturated_from, Some(50));
        let t = s.three.unwrap();
        assert_eq!(t.behaviour, Behaviour::Oscillating);
        assert_eq!(t.order, None);
    }

    /// No triple of ratio 2, no three-grid statistics; the pair orders remain.
    #[test]
    fn two_levels_give_pair_orders_only() {
        let s = analyse(&levels(|h| h * h, &[20, 30]));
        assert!(s.three.is_none());
        let p = s.pair_orders[0].unwrap();
        assert!((p - 2.0).abs() < 1e-9);
    }
}
