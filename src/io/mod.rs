//! Output files. Every file is written to a temporary name and renamed, so a reader never sees
//! half a file.
//!
//! - CSV tables (pandas, gnuplot): time series, summaries; SI units in the column names;
//! - [`snapshot`]: Parquet snapshots for the analyses (`pandas.read_parquet`);
//! - [`vtk`]: ParaView frames (`.vtp` polydata with a `.pvd` time collection);
//! - [`checkpoint`]: exact restart files;
//! - [`writer`]: the run folder, written as a run goes.

pub mod checkpoint;
mod fault;
pub mod snapshot;
pub mod table;
pub mod vtk;
pub mod writer;

pub use writer::RunWriter;

use crate::{Error, Particles};
use std::io::Write;
use std::path::Path;

/// The error for a failed read or write of `path`, naming the file.
pub fn io_err(path: &Path, source: std::io::Error) -> Error {
    Error::Io { path: path.display().to_string(), source }
}

/// Write `contents` to `path` atomically (write `path.tmp`, then rename).
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let tmp = path.with_extension("tmp");
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        match fault::next_write() {
            None => f.write_all(contents)?,
            Some(what) => {
                f.write_all(&contents[..contents.len() / 2])?;
                f.sync_all()?;
                match what {
                    fault::Fault::Abort => std::process::abort(),
                    fault::Fault::Full => return Err(std::io::Error::from_raw_os_error(28)),
                }
            }
        }
        f.sync_all()
    })();
    if let Err(e) = written {
        // A full disk or a failing device: leave no partial temporary file behind (best effort).
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(&tmp, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
}

/// The grains as CSV: `id,x,y,z,vx,vy,vz,wx,wy,wz,radius` (m, m/s, rad/s, m).
pub fn grains_csv(p: &Particles) -> String {
    let mut s = table::CsvTable::new(&[
        "id", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s", "radius_m",
    ]);
    for i in 0..p.len() {
        let (x, v, w) = (p.position[i], p.velocity[i], p.omega[i]);
        let mut row = vec![p.id[i].to_string()];
        row.extend([x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z, p.radius[i]].map(|q| format!("{q:e}")));
        s.row(row);
    }
    s.finish()
}

/// The grains as a legacy VTK polydata file (ParaView: apply the Glyph filter with the `radius`
/// array as scale, mode "scalar", factor 2 for spheres of the right size).
pub fn grains_vtk(p: &Particles) -> String {
    let n = p.len();
    let mut s = format!("# vtk DataFile Version 3.0\nsablier grains\nASCII\nDATASET POLYDATA\nPOINTS {n} double\n");
    for x in &p.position {
        s.push_str(&format!("{:e} {:e} {:e}\n", x.x, x.y, x.z));
    }
    s.push_str(&format!("VERTICES {n} {}\n", 2 * n));
    for i in 0..n {
        s.push_str(&format!("1 {i}\n"));
    }
    s.push_str(&format!("POINT_DATA {n}\nSCALARS radius double 1\nLOOKUP_TABLE default\n"));
    for r in &p.radius {
        s.push_str(&format!("{r:e}\n"));
    }
    s.push_str("SCALARS id int 1\nLOOKUP_TABLE default\n");
    for id in &p.id {
        s.push_str(&format!("{id}\n"));
    }
    s.push_str("VECTORS velocity double\n");
    for v in &p.velocity {
        s.push_str(&format!("{:e} {:e} {:e}\n", v.x, v.y, v.z));
    }
    s
}
