//! The card's questions ("which choice is better, by how much, at what cost"), answered from
//! the one-factor families: around a base, at the finest resolution of each problem a family
//! ran on, the clean member with the lowest error, against the base's own clean run there.

use super::verdicts::{larger_se, usable};
use crate::study::store::Record;

/// The families the card asks about, with the words a reader asks them in.
pub const QUESTIONS: &[(&str, &str)] = &[
    ("density", "Density form"),
    ("viscosity", "Viscous operator"),
    ("kernel", "Kernel"),
    ("h_over_dx", "h/Δx"),
    ("wall", "Wall treatment"),
    ("eos", "Equation of state"),
    ("integrator", "Integrator"),
];

/// A difference smaller than this share of the base's error is no difference.
pub const SAME_WITHIN: f64 = 0.01;

/// One problem of a family around a base: its finest resolution, the best clean member
/// there and the base's own run.
#[derive(Debug)]
pub struct Cell<'a> {
    pub scene: &'a str,
    pub nx: usize,
    pub best: Option<&'a Record>,
    /// The base's run at (scene, nx), if it is clean.
    pub base: Option<&'a Record>,
    pub members: usize,
    pub clean: usize,
}

impl Cell<'_> {
    /// The best member's error and wall time over the base's.
    pub fn ratios(&self) -> Option<(f64, f64)> {
        let (b, base) = (self.best?, self.base?);
        let e = b.error()? / base.error()?;
        Some((e, b.wall_seconds / base.wall_seconds.max(1e-9)))
    }

    /// Whether the best member's error is lower than the base's beyond noise: by more than
    /// two standard errors of the difference and more than [`SAME_WITHIN`] of the base's
    /// error. `None` when they cannot be told apart (or one is missing).
    pub fn better(&self) -> Option<bool> {
        let (b, base) = (self.best?, self.base?);
        let (e, eb) = (b.error()?, base.error()?);
        let se = |r: &Record| larger_se(r.u_sem, r.v_sem);
        let noise = (2.0 * se(b).hypot(se(base))).max(SAME_WITHIN * eb);
        ((e - eb).abs() > noise).then_some(e < eb)
    }
}

/// The cells of `family` among `rows` (the runs of one base, fixed-step runs left out), one
/// per problem in first-seen order, at the finest nx the family ran there.
pub fn cells<'a>(rows: &[&'a Record], family: &str) -> Vec<Cell<'a>> {
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows.iter().filter(|r| r.family == family) {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    scenes
        .into_iter()
        .filter_map(|scene| {
            let at = |r: &&&Record| r.family == family && r.scene == scene;
            let nx = rows.iter().filter(at).map(|r| r.nx).max()?;
            let here: Vec<&Record> = rows
                .iter()
                .filter(at)
                .filter(|r| r.nx == nx)
                .copied()
                .collect();
            let base = rows
                .iter()
                .find(|r| r.family == "base" && r.scene == scene && r.nx == nx && usable(r));
            // A member that is the base itself (its own value) is not an alternative to it.
            let other = |r: &&&Record| base.is_none_or(|b| b.key != r.key);
            let best = here
                .iter()
                .filter(|r| usable(r))
                .filter(other)
                .min_by(|a, b| {
                    let e = |r: &Record| r.error().unwrap_or(f64::INFINITY);
                    e(a).total_cmp(&e(b))
                });
            Some(Cell {
                scene,
                nx,
                best: best.copied(),
                base: base.copied(),
                members: here.len(),
                clean: here.iter().filter(|r| usable(r)).count(),
            })
        })
        .collect()
}

/// The base's own value of a family's key.
pub fn base_value(r: &Record, family: &str) -> String {
    match family {
        "kernel" => r.kernel.clone(),
        "density" => r.density.clone(),
        "viscosity" => r.viscosity.clone(),
        "wall" => r.wall.clone(),
        "eos" => r.eos.clone(),
        "integrator" => r.integrator.clone(),
        "h_over_dx" => format!("{}", r.h_over_dx),
        _ => "its own value".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The best clean member at the finest nx is compared with the clean base there; a
    /// flagged member with a lower error is not the answer.
    #[test]
    fn the_answer_is_the_best_clean_member_at_the_finest_level() {
        let row = |family: &str, member: &str, nx: usize, u: f64, clean: bool| Record {
            key: format!("{family}-{member}-{nx}"),
            family: family.into(),
            member: member.into(),
            nx,
            u_rms: Some(u),
            v_rms: Some(u),
            clean,
            wall_seconds: 2.0,
            ..Record::example()
        };
        let rows = [
            row("base", "base", 40, 0.02, true),
            row("kernel", "a", 20, 0.001, true),
            row("kernel", "a", 40, 0.03, true),
            row("kernel", "b", 40, 0.01, true),
            row("kernel", "c", 40, 0.001, false),
        ];
        let refs: Vec<&Record> = rows.iter().collect();
        let c = &cells(&refs, "kernel")[0];
        assert_eq!((c.nx, c.members, c.clean), (40, 3, 2));
        assert_eq!(c.best.map(|r| r.member.as_str()), Some("b"));
        let (e, t) = c.ratios().unwrap();
        assert!((e - 0.5).abs() < 1e-12 && (t - 1.0).abs() < 1e-12);
        assert_eq!(c.better(), Some(true));
        // The base's own row listed as a member is no alternative to it.
        let same = Record {
            family: "kernel".into(),
            ..rows[0].clone()
        };
        let refs = [&rows[0], &same];
        assert!(cells(&refs, "kernel")[0].best.is_none());
    }
}
