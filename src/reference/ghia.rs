//! Ghia, Ghia & Shin (1982), Tables I and II: centreline velocities of the lid-driven cavity
//! at 17 points per line (walls included), from the checked copies in reference_data/.
//! Values listed in ghia1982_known_issues.csv as misprints are kept but left out of norms.

use crate::error::{Error, Result};

const U_TABLE: &str = include_str!("../../reference_data/ghia1982_u_vertical_centerline.csv");
const V_TABLE: &str = include_str!("../../reference_data/ghia1982_v_horizontal_centerline.csv");
const ISSUES: &str = include_str!("../../reference_data/ghia1982_known_issues.csv");

/// One tabulated point: coordinate along the line, value, and whether it enters error norms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefPoint {
    pub s: f64,
    pub value: f64,
    pub in_norm: bool,
}

/// Reynolds numbers tabulated by Ghia.
pub const RE: [u32; 7] = [100, 400, 1000, 3200, 5000, 7500, 10000];

fn parse(table: &str, name: &str, re: u32, issue_tag: &str) -> Result<Vec<RefPoint>> {
    let err = |m: String| Error::Reference {
        path: name.into(),
        message: m,
    };
    let mut lines = table.lines();
    let header = lines.next().ok_or_else(|| err("empty table".into()))?;
    let col = header
        .split(',')
        .position(|c| c == format!("Re{re}"))
        .ok_or_else(|| err(format!("no column Re{re}; Ghia tabulates Re = {RE:?}")))?;
    let bad: Vec<f64> = ISSUES
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.splitn(4, ',').collect();
            let hit = f.first() == Some(&issue_tag)
                && f.get(1).and_then(|r| r.parse::<u32>().ok()) == Some(re);
            // Only misprints, not one transcription's slip against the printed value.
            let misprint = l.contains("Exclude");
            hit.then(|| f.get(2)?.split('=').nth(1)?.parse().ok())
                .flatten()
                .filter(|_| misprint)
        })
        .collect();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |i: usize| {
                f.get(i)
                    .and_then(|v| v.trim().parse::<f64>().ok())
                    .ok_or_else(|| err(format!("bad row '{l}'")))
            };
            let s = num(0)?;
            let wall = s == 0.0 || s == 1.0;
            Ok(RefPoint {
                s,
                value: num(col)?,
                in_norm: !wall && !bad.iter().any(|b| (b - s).abs() < 1e-6),
            })
        })
        .collect()
}

/// u on the vertical centreline x = 0.5, by y ascending.
pub fn u_vertical(re: u32) -> Result<Vec<RefPoint>> {
    parse(
        U_TABLE,
        "ghia1982_u_vertical_centerline.csv",
        re,
        "TableI_u",
    )
}

/// v on the horizontal centreline y = 0.5, by x ascending.
pub fn v_horizontal(re: u32) -> Result<Vec<RefPoint>> {
    parse(
        V_TABLE,
        "ghia1982_v_horizontal_centerline.csv",
        re,
        "TableII_v",
    )
}

const VORTEX: &str = include_str!("../../reference_data/ghia1982_vortex_centres.csv");

/// Primary vortex centre (x, y, ψ) from ghia1982_vortex_centres.csv, for the rows whose
/// verification column says they agree across transcriptions (Re = 100, 400, 1000).
pub fn primary_vortex(re: u32) -> Option<(f64, f64, f64)> {
    VORTEX.lines().skip(1).find_map(|l| {
        let f: Vec<&str> = l.splitn(6, ',').collect();
        let ok = f.get(1) == Some(&"primary")
            && f.get(5)
                .is_some_and(|v| v.contains("agree digit-for-digit"));
        (ok && f[0].parse::<u32>().ok() == Some(re))
            .then(|| Some((f[2].parse().ok()?, f[3].parse().ok()?, f[4].parse().ok()?)))
            .flatten()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_load_with_walls_and_misprints_excluded() {
        let u = u_vertical(100).unwrap();
        assert_eq!(u.len(), 17);
        assert_eq!(u.iter().filter(|p| p.in_norm).count(), 15);
        assert_eq!(u[16].value, 1.0);
        let v = v_horizontal(400).unwrap();
        let p = v.iter().find(|p| (p.s - 0.9063).abs() < 1e-9).unwrap();
        assert!(!p.in_norm && p.value == -0.23827);
        assert!(u_vertical(123).is_err());
        assert_eq!(primary_vortex(100), Some((0.6172, 0.7344, -0.103423)));
        assert_eq!(primary_vortex(3200), None);
    }
}
