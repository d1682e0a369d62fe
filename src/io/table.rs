//! The CSV tables sablier writes and reads (`summary.csv`, `discharge.csv`, `energy.csv`,
//! `walls.csv`, `snapshots/index.csv`, the analysis tables, the reference data), through the `csv`
//! crate both ways. Written ([`CsvTable`]): optional `#` comment lines (provenance), a header row,
//! one row per record, fields quoted only where they must be (a comma, a quote or a line break in a
//! name), `\n` line ends; the numbers are formatted by the caller, with the precision each table
//! documents. Read ([`Table`]): a header row, `#` lines skipped, fields trimmed, rows of any
//! length (the caller checks what it reads).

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

/// A CSV table being written: `#` comment lines, then the header, then the rows.
pub struct CsvTable {
    writer: csv::Writer<Vec<u8>>,
}

impl CsvTable {
    /// A table with these column names.
    pub fn new(header: &[&str]) -> Self {
        Self::with_comments("", header)
    }

    /// A table that starts with `comments` (each line written after `# `), then these column names.
    pub fn with_comments(comments: &str, header: &[&str]) -> Self {
        let mut head = Vec::new();
        for line in comments.lines() {
            head.extend_from_slice(b"# ");
            head.extend_from_slice(line.as_bytes());
            head.push(b'\n');
        }
        let mut writer =
            csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).flexible(true).from_writer(head);
        writer.write_record(header).expect("writing to memory cannot fail");
        Self { writer }
    }

    /// A writer that appends to `out`: `\n` line ends, rows of any length.
    fn writer(out: Vec<u8>) -> csv::Writer<Vec<u8>> {
        csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).flexible(true).from_writer(out)
    }

    /// Append one row (the caller formats the numbers).
    pub fn row<I, T>(&mut self, fields: I)
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        self.writer.write_record(fields).expect("writing to memory cannot fail");
    }

    /// Append a `# ` comment line after the rows so far (a note on the table that the readers skip).
    pub fn comment(&mut self, line: &str) {
        let writer = std::mem::replace(&mut self.writer, Self::writer(Vec::new()));
        let mut out = writer.into_inner().expect("writing to memory cannot fail");
        out.extend_from_slice(b"# ");
        out.extend_from_slice(line.as_bytes());
        out.push(b'\n');
        self.writer = Self::writer(out);
    }

    /// The table's text.
    pub fn finish(self) -> String {
        let bytes = self.writer.into_inner().expect("writing to memory cannot fail");
        String::from_utf8(bytes).expect("every field was text")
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

    /// What the writer writes, the reader reads back: comments skipped, a name with a comma and a
    /// quote quoted and read back whole, plain fields written as they are (`a,1.5,m`).
    #[test]
    fn written_tables_read_back() {
        let mut w = CsvTable::with_comments("provenance\nsecond line", &["name", "value", "unit"]);
        w.row(["a", "1.5", "m"]);
        w.row(["cone, \"upper\"", "2e-3", "m"]);
        w.comment("a note");
        w.row(["b", "3", "s"]);
        let text = w.finish();
        assert!(text.starts_with("# provenance\n# second line\nname,value,unit\na,1.5,m\n"), "{text}");
        assert!(text.ends_with("m\n# a note\nb,3,s\n"), "{text}");
        let t = Table::parse(&text, "t").unwrap();
        assert_eq!(t.rows[1], ["cone, \"upper\"", "2e-3", "m"]);
    }
}
