//! The steady window of a run's snapshots and the tables' readers, shared by the analyses
//! ([`super::analyze`], [`super::factors`]): the snapshot index, the columns of a Parquet table,
//! the steady snapshots and the free-surface crop.

use sablier::io::snapshot;
use sablier::io::table::Table;
use sablier::scene::Scene;
use sablier::{Error, Vec3};
use std::path::Path;

/// One line of `snapshots/index.csv`.
#[derive(Clone, Debug)]
pub(crate) struct Entry {
    pub(crate) index: u64,
    pub(crate) time: f64,
    pub(crate) phase: String,
}

/// The snapshot index of a run (`snapshots/index.csv`).
pub(crate) fn read_index(path: &Path) -> Result<Vec<Entry>, Error> {
    let table = Table::read(path)?;
    table
        .rows
        .iter()
        .map(|row| {
            let bad = || Table::malformed(path, row);
            Ok(Entry {
                index: row.first().and_then(|f| f.parse().ok()).ok_or_else(bad)?,
                time: Table::number(row, 2).ok_or_else(bad)?,
                phase: row.get(3).ok_or_else(bad)?.clone(),
            })
        })
        .collect()
}

pub(crate) fn column<'a>(names: &[String], cols: &'a [Vec<f64>], name: &str, path: &Path) -> Result<&'a [f64], Error> {
    names
        .iter()
        .position(|n| n == name)
        .map(|k| cols[k].as_slice())
        .ok_or_else(|| Error::Scene { origin: path.display().to_string(), message: format!("no column `{name}`") })
}

pub(crate) fn vectors(names: &[String], cols: &[Vec<f64>], prefix: [&str; 3], path: &Path) -> Result<Vec<Vec3>, Error> {
    let (x, y, z) = (
        column(names, cols, prefix[0], path)?,
        column(names, cols, prefix[1], path)?,
        column(names, cols, prefix[2], path)?,
    );
    Ok((0..x.len()).map(|i| Vec3::new(x[i], y[i], z[i])).collect())
}

/// Duration of the trajectory plot (s), thesis Fig. 29.
/// A value of a run's `summary.csv` (quantity,value,unit), if present and finite.
pub fn summary_value(dir: &Path, quantity: &str) -> Option<f64> {
    let table = Table::read(&dir.join("summary.csv")).ok()?;
    let row = table.rows.iter().find(|r| r.first().is_some_and(|q| q == quantity))?;
    Table::number(row, 1).filter(|v| v.is_finite())
}

/// The snapshots of the steady discharge of the run in `dir`: those taken while discharging, from
/// the opening plus the scene's `discharge.transient` on (at least 8).
pub(crate) fn steady_snapshots(dir: &Path, scene: &Scene) -> Result<Vec<Entry>, Error> {
    let index = read_index(&dir.join("snapshots").join("index.csv"))?;
    let first_open = index.iter().find(|e| e.phase == "discharging").map(|e| e.time).ok_or_else(|| {
        Error::invalid(
            "run",
            dir.display(),
            "a run with snapshots of the discharge (it never opened, or has no snapshots)",
        )
    })?;
    // The opening time from the run's summary; without one, the first snapshot of the discharge.
    let t_open = summary_value(dir, "opening_time").unwrap_or(first_open);
    let start = t_open + scene.discharge.transient;
    let chosen: Vec<Entry> = index.into_iter().filter(|e| e.phase == "discharging" && e.time >= start - 1e-9).collect();
    if chosen.len() < 8 {
        return Err(Error::invalid(
            "run",
            dir.display(),
            &format!("at least 8 snapshots of the steady discharge (after t = {start:.3} s); it has {}", chosen.len()),
        ));
    }
    Ok(chosen)
}

/// The free-surface crop (m) over the snapshots `chosen`. The surface height at distance r from
/// the axis is the highest grain centre in the ring [r, r + 2R); the crop is 4R below the lowest
/// such height over the rings and the snapshots, so that no window sees the grains landing after
/// reinsertion.
pub(crate) fn free_surface_crop(dir: &Path, chosen: &[Entry], scene: &Scene) -> Result<f64, Error> {
    let c = scene.container();
    let r = scene.grains.radius;
    let ring = 2.0 * r;
    let rings = (c.top_radius / ring).ceil() as usize + 1;
    let mut z_crop = f64::INFINITY;
    for e in chosen {
        let p = dir.join("snapshots").join(format!("grains_{:06}.parquet", e.index));
        let (names, cols) = snapshot::read_table(&p)?;
        let x = vectors(&names, &cols, ["x_m", "y_m", "z_m"], &p)?;
        let mut surface = vec![f64::NEG_INFINITY; rings];
        for q in x.iter().filter(|q| q.z > c.z_orifice) {
            let k = (((q.x * q.x + q.y * q.y).sqrt() / ring) as usize).min(rings - 1);
            surface[k] = surface[k].max(q.z);
        }
        let lowest = surface.iter().copied().filter(|z| z.is_finite()).fold(f64::INFINITY, f64::min);
        z_crop = z_crop.min(lowest);
    }
    Ok(z_crop - 4.0 * r)
}
