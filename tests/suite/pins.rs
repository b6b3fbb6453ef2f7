//! The paper's cases pinned to every printed digit.

use super::common::*;

/// Five problems at nx = 20 (taylor-green from both starts), with the paper's scheme and
/// with `recommended-summation`, pinned to every printed digit: any change of any bit fails,
/// and a deliberate change of the numerics updates the pins in the same commit, which says
/// what moved and why.
#[test]
fn paper_cases_are_pinned() {
    let pins: &[(&str, &str, u64, &str, [Option<f64>; 3])] = PINS;
    let mut got = Vec::new();
    for &(scene, name, ..) in pins {
        let r = go(scene, name, 20);
        if (scene, name) == ("cavity-re100", "recommended-summation") {
            // Scored over the 24 L/U that end with the run, after the verdict.
            let [a, b] = r.window.unwrap();
            assert!((b - a - 24.0).abs() < 0.05 && b > 24.0, "window {a}-{b}");
        }
        let e = &r.errors;
        let first = e.field_rms.or(r.checkpoints.first().map(|c| c.l2));
        got.push((
            scene,
            name,
            r.steps,
            r.status.label(),
            [first, e.u_rms, e.v_rms],
        ));
    }
    assert_eq!(got.as_slice(), pins, "got {got:#?}");
}

type Pin = (
    &'static str,
    &'static str,
    u64,
    &'static str,
    [Option<f64>; 3],
);

const PINS: &[Pin] = &[
    (
        "stokes-mms",
        "paper",
        3800,
        "not-steady",
        [
            Some(130.0975697319111),
            Some(0.1419084293816846),
            Some(0.14190842938167184),
        ],
    ),
    (
        "stokes-mms",
        "recommended-summation",
        512,
        "steady",
        [
            Some(0.01947337811252009),
            Some(0.008379035949888609),
            Some(0.008379035949888659),
        ],
    ),
    ("cavity-re1", "paper", 60, "failed", [None, None, None]),
    (
        "cavity-re1",
        "recommended-summation",
        5477,
        "drifting",
        [None, Some(0.007844808391896092), Some(0.006669000046446445)],
    ),
    ("cavity-re100", "paper", 13, "failed", [None, None, None]),
    (
        "cavity-re100",
        "recommended-summation",
        40219,
        "steady",
        [None, Some(0.020807232028488255), Some(0.014041467902413918)],
    ),
    (
        "taylor-green-aligned",
        "paper",
        1675,
        "completed",
        [Some(0.6898136977472749), None, None],
    ),
    (
        "taylor-green-aligned",
        "recommended-summation",
        1658,
        "completed",
        [Some(0.30142453027219246), None, None],
    ),
    (
        "taylor-green",
        "paper",
        1665,
        "completed",
        [Some(0.8272673080210876), None, None],
    ),
    (
        "taylor-green",
        "recommended-summation",
        1684,
        "completed",
        [Some(0.11368866498048232), None, None],
    ),
    (
        "poiseuille",
        "paper",
        438,
        "failed",
        [Some(9.457998394094673), None, None],
    ),
    (
        "poiseuille",
        "recommended-summation",
        3040,
        "steady",
        [
            Some(0.00821136108525897),
            Some(0.0038464073021480193),
            Some(1.5150149087510212e-13),
        ],
    ),
];
