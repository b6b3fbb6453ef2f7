//! ParaView output: each frame as two VTK XML unstructured grids of vertex cells
//! (`vtk/fluid_<step>.vtu`, `vtk/wall_<step>.vtu`), and one `particles.pvd` time series
//! that names both as parts 0 and 1 of each time step. Written with vtkio, base64 binary
//! f64, so values round-trip exactly. Fluid and wall are separate files so that the fluid
//! file is row for row what field.csv holds at that time. Periodic problems have no wall part.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, IOBuffer, UnstructuredGridPiece,
    Version, VertexNumbers, Vtk,
};

use crate::error::Result;
use crate::frame::{Frame, Particles};

/// A time series being written into `dir`.
pub struct Series {
    dir: PathBuf,
    /// (time, file) of each part written, in order.
    written: Vec<(f64, String, u8)>,
    last_step: Option<u64>,
}

impl Series {
    pub fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir.join("vtk"))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            written: Vec::new(),
            last_step: None,
        })
    }

    /// Writes a frame, once per step (a forced write at the step just written is a no-op).
    pub fn write(&mut self, f: &Frame) -> Result<()> {
        if self.last_step == Some(f.step) {
            return Ok(());
        }
        self.last_step = Some(f.step);
        for (part, (name, p, kind)) in [("fluid", &f.fluid, 0u8), ("wall", &f.wall, 1)]
            .into_iter()
            .enumerate()
        {
            if p.x.is_empty() {
                continue; // no walls (periodic problems)
            }
            let file = format!("vtk/{name}_{:08}.vtu", f.step);
            export(&self.dir.join(&file), p, kind)?;
            self.written.push((f.t, file, part as u8));
        }
        Ok(())
    }

    /// Writes `particles.pvd`, the index ParaView opens.
    pub fn finish(self) -> Result<()> {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, file, part) in &self.written {
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t}\" group=\"\" part=\"{part}\" file=\"{file}\"/>"
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        std::fs::write(self.dir.join("particles.pvd"), s)?;
        Ok(())
    }
}

fn scalars(name: &str, data: Vec<f64>) -> Attribute {
    Attribute::scalars(name, 1).with_data(data)
}

fn vectors(name: &str, u: &[f64], v: &[f64]) -> Attribute {
    let data: Vec<f64> = u.iter().zip(v).flat_map(|(&a, &b)| [a, b, 0.0]).collect();
    Attribute::generic(name, 3).with_data(data)
}

/// One kind of particle as a `.vtu` file: points (x, y, 0), one vertex cell per point, and
/// the fields velocity, u, v, rho, p, kind (0 fluid, 1 wall) and the exact velocity if any.
fn export(path: &Path, p: &Particles, kind: u8) -> Result<()> {
    let n = p.x.len();
    let points: Vec<f64> =
        p.x.iter()
            .zip(&p.y)
            .flat_map(|(&x, &y)| [x, y, 0.0])
            .collect();
    let mut point = vec![
        vectors("velocity", &p.u, &p.v),
        scalars("u", p.u.clone()),
        scalars("v", p.v.clone()),
        scalars("rho", p.rho.clone()),
        scalars("p", p.p.clone()),
        Attribute::scalars("kind", 1).with_data(vec![kind; n]),
    ];
    if let Some((ue, ve)) = &p.exact {
        point.push(vectors("velocity_exact", ue, ve));
    }
    let piece = UnstructuredGridPiece {
        points: IOBuffer::F64(points),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity: (0..n as u64).collect(),
                offsets: (1..=n as u64).collect(),
            },
            types: vec![CellType::Vertex; n],
        },
        data: Attributes {
            point,
            cell: vec![],
        },
    };
    let vtk = Vtk {
        version: Version::new(),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::inline(piece),
        file_path: None,
    };
    vtk.export(path)
        .map_err(|e| std::io::Error::other(format!("{}: {e}", path.display())).into())
}
