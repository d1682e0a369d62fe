//! Analysis snapshots as Parquet files (Apache Parquet, snappy-compressed columns), one file per
//! snapshot and table; `pandas.read_parquet(path)` (with pyarrow) or any Parquet reader opens them.
//!
//! - `grains_NNNNNN.parquet`: `id`, `x_m`, `y_m`, `z_m`, `vx_m_s`, `vy_m_s`, `vz_m_s`, `wx_rad_s`,
//!   `wy_rad_s`, `wz_rad_s` (not with `output.snapshot_columns = "analysis"`), `radius_m`;
//! - `walls_NNNNNN.parquet`: one row per grain-wall contact: `grain`, `wall` (index in `walls.csv`),
//!   the contact point `px_m`, `py_m`, `pz_m`, and the force on the wall `fx_N`, `fy_N`, `fz_N`;
//! - `contacts_NNNNNN.parquet` (when asked): one row per grain-grain contact: `grain_a`, `grain_b`,
//!   the contact point and the force on `grain_a`.
//!
//! The file's key-value metadata holds `time_s` and `step`.

use crate::world::ContactRecord;
use crate::{Error, Particles};
use parquet::basic::Compression;
use parquet::data_type::{DoubleType, Int32Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::RowAccessor;
use parquet::schema::parser::parse_message_type;
use std::path::Path;
use std::sync::Arc;

/// One column of a table.
pub enum Column {
    /// 32-bit integers (ids, indices).
    Int(&'static str, Vec<i32>),
    /// Doubles.
    Double(&'static str, Vec<f64>),
}

fn pq_err(path: &Path, e: parquet::errors::ParquetError) -> Error {
    Error::Io { path: path.display().to_string(), source: std::io::Error::other(e.to_string()) }
}

/// Write `columns` (all the same length) as a Parquet file at `path`, atomically.
pub fn write_table(path: &Path, columns: &[Column], metadata: &[(&str, String)]) -> Result<(), Error> {
    let fields: Vec<String> = columns
        .iter()
        .map(|c| match c {
            Column::Int(n, _) => format!("REQUIRED INT32 {n};"),
            Column::Double(n, _) => format!("REQUIRED DOUBLE {n};"),
        })
        .collect();
    let schema = Arc::new(
        parse_message_type(&format!("message table {{ {} }}", fields.join(" "))).map_err(|e| pq_err(path, e))?,
    );
    let kv = metadata.iter().map(|(k, v)| KeyValue::new(k.to_string(), v.clone())).collect();
    let props = Arc::new(
        WriterProperties::builder().set_compression(Compression::SNAPPY).set_key_value_metadata(Some(kv)).build(),
    );
    let mut buf = Vec::new();
    {
        let mut w = SerializedFileWriter::new(&mut buf, schema, props).map_err(|e| pq_err(path, e))?;
        let mut rg = w.next_row_group().map_err(|e| pq_err(path, e))?;
        let mut k = 0;
        while let Some(mut col) = rg.next_column().map_err(|e| pq_err(path, e))? {
            match &columns[k] {
                Column::Int(_, v) => col.typed::<Int32Type>().write_batch(v, None, None),
                Column::Double(_, v) => col.typed::<DoubleType>().write_batch(v, None, None),
            }
            .map_err(|e| pq_err(path, e))?;
            col.close().map_err(|e| pq_err(path, e))?;
            k += 1;
        }
        rg.close().map_err(|e| pq_err(path, e))?;
        w.close().map_err(|e| pq_err(path, e))?;
    }
    super::write_atomic(path, &buf)
}

/// Read every column of a Parquet table written by [`write_table`] as doubles (integers
/// converted), with the column names. A damaged file is an error naming it: the `parquet` crate
/// panics on some damaged pages (tests/fuzz.rs found one in its bit unpacking), so its reader runs
/// under `catch_unwind` and such a panic becomes that error.
pub fn read_table(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), Error> {
    std::panic::catch_unwind(|| read_table_unguarded(path)).unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("a panic");
        Err(Error::Io {
            path: path.display().to_string(),
            source: std::io::Error::other(format!("a damaged Parquet file (its reader failed: {why})")),
        })
    })
}

fn read_table_unguarded(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), Error> {
    let file = std::fs::File::open(path).map_err(|e| super::io_err(path, e))?;
    let reader = SerializedFileReader::new(file).map_err(|e| pq_err(path, e))?;
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let names: Vec<String> = schema.columns().iter().map(|c| c.name().to_string()).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for row in reader.get_row_iter(None).map_err(|e| pq_err(path, e))? {
        let row = row.map_err(|e| pq_err(path, e))?;
        for (k, col) in cols.iter_mut().enumerate() {
            let v = row.get_double(k).or_else(|_| row.get_int(k).map(f64::from)).map_err(|e| pq_err(path, e))?;
            col.push(v);
        }
    }
    Ok((names, cols))
}

/// The grain table of a snapshot: id, centre (of mass, m), velocity (m/s), angular velocity
/// (rad/s), radius (m; a clump's bounding radius) and, when orientation is tracked (clumps), the
/// unit quaternion `qw, qx, qy, qz` that maps the body's principal-axes frame to the world.
/// `spins = false` leaves out the angular velocity (what the analyses read, 27 % smaller).
pub fn grains(p: &Particles, spins: bool) -> Vec<Column> {
    let c = |f: &dyn Fn(usize) -> f64| (0..p.len()).map(f).collect::<Vec<f64>>();
    let mut columns = vec![
        Column::Int("id", p.id.iter().map(|&i| i as i32).collect()),
        Column::Double("x_m", c(&|i| p.position[i].x)),
        Column::Double("y_m", c(&|i| p.position[i].y)),
        Column::Double("z_m", c(&|i| p.position[i].z)),
        Column::Double("vx_m_s", c(&|i| p.velocity[i].x)),
        Column::Double("vy_m_s", c(&|i| p.velocity[i].y)),
        Column::Double("vz_m_s", c(&|i| p.velocity[i].z)),
    ];
    if spins {
        columns.push(Column::Double("wx_rad_s", c(&|i| p.omega[i].x)));
        columns.push(Column::Double("wy_rad_s", c(&|i| p.omega[i].y)));
        columns.push(Column::Double("wz_rad_s", c(&|i| p.omega[i].z)));
    }
    columns.push(Column::Double("radius_m", p.radius.clone()));
    if let Some(o) = &p.orientation {
        columns.push(Column::Double("qw", c(&|i| o.q[i].w)));
        columns.push(Column::Double("qx", c(&|i| o.q[i].i)));
        columns.push(Column::Double("qy", c(&|i| o.q[i].j)));
        columns.push(Column::Double("qz", c(&|i| o.q[i].k)));
    }
    columns
}

/// A contact table; `names` are the two party columns, then the point and force columns.
pub fn contacts(records: &[ContactRecord], names: [&'static str; 2], force: [&'static str; 3]) -> Vec<Column> {
    let c = |f: &dyn Fn(&ContactRecord) -> f64| records.iter().map(f).collect::<Vec<f64>>();
    vec![
        Column::Int(names[0], records.iter().map(|r| r.a as i32).collect()),
        Column::Int(names[1], records.iter().map(|r| r.b as i32).collect()),
        Column::Double("px_m", c(&|r| r.point.x)),
        Column::Double("py_m", c(&|r| r.point.y)),
        Column::Double("pz_m", c(&|r| r.point.z)),
        Column::Double(force[0], c(&|r| r.force.x)),
        Column::Double(force[1], c(&|r| r.force.y)),
        Column::Double(force[2], c(&|r| r.force.z)),
    ]
}
