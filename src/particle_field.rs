//! Another code's particles for `sphbench score`: positions and velocities (and the time) read
//! from a CSV table or a VTK XML unstructured grid (.vtu, what vtkio reads: inline, or appended
//! as one base64 stream), brought to the units of our field.csv (x/L, u/U, t in
//! the problem's time unit) by the caller's scales. docs/usage.md, "Scoring another code's
//! field", documents both formats.

use std::path::{Path, PathBuf};

/// The particles at one time, in our units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Time in the problem's time unit, where the file (or the caller) gives one.
    pub t: Option<f64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
}

/// Where each quantity is in the file: a CSV column, or a VTK point array (`name`, or
/// `name[k]` for component k of a vector array; x and y default to the grid's points).
#[derive(Clone, Debug)]
pub struct Columns {
    pub x: Option<String>,
    pub y: Option<String>,
    pub u: String,
    pub v: String,
    pub t: String,
}

impl Default for Columns {
    fn default() -> Self {
        Self {
            x: None,
            y: None,
            u: "u".into(),
            v: "v".into(),
            t: "t".into(),
        }
    }
}

/// What one unit of ours is in the file's units: a file in metres of a box L = 1 mm has
/// `length = 1e-3`. Ours are x/L, u/U and t in the problem's time unit.
#[derive(Clone, Copy, Debug)]
pub struct Scales {
    pub length: f64,
    pub speed: f64,
    pub time: f64,
}

impl Default for Scales {
    fn default() -> Self {
        Self {
            length: 1.0,
            speed: 1.0,
            time: 1.0,
        }
    }
}

/// Why a field file was refused; `line` is the CSV line (1 is the header) or the VTK point
/// index.
#[derive(Debug, thiserror::Error)]
#[error("{path}{}: {reason}", where_.as_ref().map(|w| format!(", {w}")).unwrap_or_default())]
pub struct FieldError {
    pub path: PathBuf,
    pub where_: Option<String>,
    pub reason: String,
}

fn err(path: &Path, where_: Option<String>, reason: impl Into<String>) -> FieldError {
    FieldError {
        path: path.to_path_buf(),
        where_,
        reason: reason.into(),
    }
}

/// The largest field file read (a 1024² run's field.csv is about 100 MB).
const LIMIT: u64 = 1 << 30;

/// Reads `path` (by its extension: `.vtu` is VTK XML, anything else CSV). A file without a
/// time takes `t` (in the file's time unit), if given.
pub fn read(
    path: &Path,
    columns: &Columns,
    scales: Scales,
    t: Option<f64>,
) -> Result<Vec<Frame>, FieldError> {
    let vtu = path.extension().is_some_and(|e| e == "vtu");
    let mut frames = match vtu {
        true => vec![read_vtu(path, columns)?],
        false => read_csv(path, columns)?,
    };
    for f in &mut frames {
        f.t = f.t.or(t).map(|t| t / scales.time);
        f.x.iter_mut()
            .chain(&mut f.y)
            .for_each(|x| *x /= scales.length);
        f.u.iter_mut()
            .chain(&mut f.v)
            .for_each(|u| *u /= scales.speed);
    }
    Ok(frames)
}

/// CSV with a header naming the columns. Rows with the same t in a run are one frame; without
/// a t column, all rows are one.
fn read_csv(path: &Path, c: &Columns) -> Result<Vec<Frame>, FieldError> {
    let text = crate::output::read_text(path, LIMIT).map_err(|e| err(path, None, e.to_string()))?;
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').map(str::trim).collect(),
        None => return Err(err(path, None, "empty file (a header line is needed)")),
    };
    let find = |name: &str| header.iter().position(|h| *h == name);
    let need = |name: &str| {
        find(name).ok_or_else(|| {
            let reason = format!("no column '{name}' (the header has: {})", header.join(", "));
            err(path, Some("line 1".into()), reason)
        })
    };
    let x = need(c.x.as_deref().unwrap_or("x"))?;
    let y = need(c.y.as_deref().unwrap_or("y"))?;
    let (u, v, t) = (need(&c.u)?, need(&c.v)?, find(&c.t));
    let mut frames: Vec<Frame> = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let at = || Some(format!("line {}", i + 1));
        let value = |k: usize| -> Result<f64, FieldError> {
            let cell = cells.get(k).ok_or_else(|| {
                err(
                    path,
                    at(),
                    format!("{} cells, the header has {}", cells.len(), header.len()),
                )
            })?;
            let x: f64 = cell.parse().map_err(|_| {
                err(
                    path,
                    at(),
                    format!("column '{}': '{cell}' is not a number", header[k]),
                )
            })?;
            match x.is_finite() {
                true => Ok(x),
                false => Err(err(
                    path,
                    at(),
                    format!("column '{}': {cell} is not finite", header[k]),
                )),
            }
        };
        let time = t.map(value).transpose()?;
        if frames.last().is_none_or(|f| f.t != time) {
            frames.push(Frame {
                t: time,
                ..Default::default()
            });
        }
        let f = frames.last_mut().expect("a frame was pushed above");
        f.x.push(value(x)?);
        f.y.push(value(y)?);
        f.u.push(value(u)?);
        f.v.push(value(v)?);
    }
    Ok(frames)
}

/// `name` or `name[k]`: the array and the component.
fn component(spec: &str) -> (&str, usize) {
    let parsed = spec
        .strip_suffix(']')
        .and_then(|s| s.rsplit_once('['))
        .and_then(|(name, k)| Some((name, k.parse().ok()?)));
    parsed.unwrap_or((spec, 0))
}

/// A VTK XML unstructured grid: every piece, points as x and y unless `c` names arrays.
fn read_vtu(path: &Path, c: &Columns) -> Result<Frame, FieldError> {
    use vtkio::model::{Attribute, DataSet};
    let vtk = vtkio::Vtk::import(path)
        .map_err(|e| err(path, None, format!("not a readable VTK file: {e}")))?;
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        return Err(err(path, None, "not an unstructured grid (.vtu)"));
    };
    let mut f = Frame::default();
    for piece in pieces {
        let p = piece
            .into_loaded_piece_data(Some(path))
            .map_err(|e| err(path, None, format!("a piece cannot be loaded: {e}")))?;
        let points: Vec<f64> = p.points.cast_into().unwrap_or_default();
        let n = points.len() / 3;
        let arrays: Vec<(String, usize, Vec<f64>)> = p
            .data
            .point
            .into_iter()
            .filter_map(|a| match a {
                Attribute::DataArray(d) => {
                    let k = d.elem.num_comp() as usize;
                    Some((d.name, k, d.data.cast_into()?))
                }
                Attribute::Field { .. } => None,
            })
            .collect();
        let get = |spec: &str| -> Result<Vec<f64>, FieldError> {
            let (name, k) = component(spec);
            let names = || {
                arrays
                    .iter()
                    .map(|a| a.0.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let (_, comps, data) = arrays.iter().find(|a| a.0 == name).ok_or_else(|| {
                err(
                    path,
                    None,
                    format!("no point array '{name}' (the file has: {})", names()),
                )
            })?;
            if k >= *comps || data.len() != n * comps {
                let reason = format!("point array '{name}' has {comps} components, not a component {k} for each of {n} points");
                return Err(err(path, None, reason));
            }
            Ok(data.iter().skip(k).step_by(*comps).copied().collect())
        };
        let coordinate = |spec: &Option<String>, k: usize| match spec {
            Some(s) => get(s),
            None => Ok(points.iter().skip(k).step_by(3).copied().collect()),
        };
        f.x.extend(coordinate(&c.x, 0)?);
        f.y.extend(coordinate(&c.y, 1)?);
        f.u.extend(get(&c.u)?);
        f.v.extend(get(&c.v)?);
    }
    let bad = (0..f.x.len()).find(|&i| {
        ![f.x[i], f.y[i], f.u[i], f.v[i]]
            .iter()
            .all(|v| v.is_finite())
    });
    match bad {
        Some(i) => Err(err(
            path,
            Some(format!("point {i}")),
            "a coordinate or a velocity is not finite",
        )),
        None => Ok(f),
    }
}
