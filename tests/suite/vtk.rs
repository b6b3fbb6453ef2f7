//! VTK output read back and compared with field.csv.

use super::common::*;

/// Point fields of a `.vtu` file, read back with vtkio: (point count, points, name → values).
fn vtu(path: &Path) -> (usize, Vec<f64>, std::collections::HashMap<String, Vec<f64>>) {
    use vtkio::model::{Attribute, DataSet};
    let vtk = vtkio::Vtk::import(path).expect("a VTK XML file");
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{}: not an unstructured grid", path.display())
    };
    let piece = pieces[0].load_piece_data(None).expect("inline piece");
    let n = piece.num_points();
    let points: Vec<f64> = piece.points.cast_into().expect("f64 points");
    let mut fields = std::collections::HashMap::new();
    for a in piece.data.point {
        if let Attribute::DataArray(d) = a {
            fields.insert(d.name.clone(), d.data.cast_into::<f64>().expect("numbers"));
        }
    }
    (n, points, fields)
}

/// `run --vtk`: every file of particles.pvd parses as VTK XML; the fluid part has one
/// point per fluid particle, the wall part one per wall particle, each tagged by `kind`;
/// the last fluid frame is field.csv's last time, value for value.
#[test]
fn vtk_output_parses_and_matches_field_csv() {
    let (_tmp, out, summary) = run_ok(&[
        "--scene",
        "cavity-re100",
        "--variant",
        "recommended-summation",
        "--nx",
        "12",
        "--t-end",
        "1",
        "--vtk",
        "--every",
        "250",
    ]);
    let counts = [
        summary["n_fluid"].as_u64().unwrap(),
        summary["n_wall"].as_u64().unwrap(),
    ];
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    let mut last_fluid = None;
    let mut sets = 0;
    for line in pvd.lines().filter(|l| l.contains("<DataSet")) {
        let attr = |k: &str| {
            line.split(&format!("{k}=\""))
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .to_string()
        };
        let part: usize = attr("part").parse().unwrap();
        let (n, points, fields) = vtu(&out.join(attr("file")));
        assert_eq!(n as u64, counts[part], "{line}");
        assert_eq!(points.len(), 3 * n);
        assert!(fields["kind"].iter().all(|&k| k == part as f64));
        for name in ["u", "v", "rho", "p"] {
            assert_eq!(fields[name].len(), n, "{name}");
        }
        if part == 0 {
            last_fluid = Some((attr("timestep").parse::<f64>().unwrap(), points, fields));
        }
        sets += 1;
    }
    assert!(
        sets >= 6,
        "frames at steps 0, 250, 500, … and the end: {sets} data sets"
    );
    let (t, points, fields) = last_fluid.unwrap();
    let text = std::fs::read_to_string(out.join("field.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let t_csv = rows.iter().map(|r| r[0]).fold(f64::MIN, f64::max);
    let rows: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == t_csv).collect();
    assert_eq!(t, t_csv);
    assert_eq!(rows.len(), fields["u"].len());
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            [points[3 * i], points[3 * i + 1]],
            [r[1], r[2]],
            "x, y of row {i}"
        );
        assert_eq!(
            [fields["u"][i], fields["v"][i]],
            [r[3], r[4]],
            "u, v of row {i}"
        );
        assert_eq!(fields["velocity"][3 * i], r[3]);
    }
}
