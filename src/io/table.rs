//! Reading the CSV tables sablier writes (`summary.csv`, `discharge.csv`, `walls.csv`,
//! `snapshots/index.csv`, the analysis tables) with the `csv` crate: a header row, lines starting
//! with `#` skipped (provenance, comments), fields trimmed, rows of any length (the caller checks
//! what it reads).

use crate::Error;
use std::path::Path;

/// A CSV table: its header and its rows, as text.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// The column names.
    pub header: Vec<String>,
    /// The rows, each a list of fields.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Parse `text`; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, Error> {
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let bad =
            |e: csv::Error| Error::Scene { origin: origin.to_string(), message: format!("not a CSV table ({e})") };
        let header = reader.headers().map_err(bad)?.iter().map(str::to_string).collect();
        let rows = reader
            .records()
            .map(|r| r.map(|r| r.iter().map(str::to_string).collect()).map_err(bad))
            .collect::<Result<_, _>>()?;
        Ok(Self { header, rows })
    }

    /// Read and parse the file `path`.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| super::io_err(path, e))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The index of the column `name`, if the header has it.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Field `k` of `row` as a number (`None` when missing or not a number).
    pub fn number(row: &[String], k: usize) -> Option<f64> {
        row.get(k).and_then(|f| f.parse().ok())
    }

    /// The error for a row of this table that lacks what its reader needs.
    pub fn malformed(origin: &Path, row: &[String]) -> Error {
        Error::Scene { origin: origin.display().to_string(), message: format!("malformed line `{}`", row.join(",")) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Comments are skipped wherever they are, fields trimmed, short rows kept, numbers parsed.
    #[test]
    fn tables_parse_with_comments_and_ragged_rows() {
        let t = Table::parse("# provenance\nquantity,value,unit\na, 1.5 ,m\n# note\nb,x\n\nc\n", "t").unwrap();
        assert_eq!(t.header, ["quantity", "value", "unit"]);
        assert_eq!(t.rows.len(), 3);
        assert_eq!(Table::number(&t.rows[0], 1), Some(1.5));
        assert_eq!((Table::number(&t.rows[1], 1), Table::number(&t.rows[2], 1)), (None, None));
        assert_eq!(t.column("unit"), Some(2));
    }
}
