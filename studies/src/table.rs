//! A recorded time series: named columns of `f64`, one row per communication point,
//! written and read as CSV (`#` lines are comments, as in data/reference/).

use crate::error::{bail, Error, Result};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Columns of `f64`, one row per communication point.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// the column names (`time` first in a run)
    pub columns: Vec<String>,
    /// the rows, each as long as `columns`
    pub rows: Vec<Vec<f64>>,
}

/// Shortest text that reads back to the same `f64` (the formatter of the XML).
pub use model_description::format_real as fmt_f64;

impl Table {
    /// An empty table of `columns`.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            rows: Vec::new(),
        }
    }

    /// Appends a row (as long as the columns).
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.rows.push(row);
    }

    /// The index of the column `name`.
    pub fn col(&self, name: &str) -> Result<usize> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| Error::Invalid(format!("no column {name}")))
    }

    /// One column's values.
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        let i = self.col(name)?;
        Ok(self.rows.iter().map(|r| r[i]).collect())
    }

    /// Writes CSV, with `comments` as leading `# ` lines.
    pub fn write_csv(&self, path: &Path, comments: &[String]) -> Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let mut w = BufWriter::new(
            std::fs::File::create(path)
                .map_err(Error::io(format!("cannot create {}", path.display())))?,
        );
        for c in comments {
            writeln!(w, "# {c}")?;
        }
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(&self.columns)?;
        for r in &self.rows {
            csv.write_record(r.iter().map(|x| fmt_f64(*x)))?;
        }
        csv.flush()?;
        Ok(())
    }

    /// Reads CSV with a header line; `#` lines are skipped and returned.
    pub fn read_csv(path: &Path) -> Result<(Self, Vec<String>)> {
        let text = std::fs::read_to_string(path)
            .map_err(Error::io(format!("cannot open {}", path.display())))?;
        let comments = text
            .lines()
            .filter_map(|l| l.strip_prefix('#'))
            .map(|c| c.trim().to_owned())
            .collect();
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let columns: Vec<String> = reader
            .headers()
            .map_err(|source| Error::Csv {
                what: format!("{}: no header", path.display()),
                source,
            })?
            .iter()
            .map(str::to_owned)
            .collect();
        if columns.is_empty() {
            bail!("{} has no header", path.display());
        }
        let mut table = Table::new(columns);
        for record in reader.records() {
            // the csv error names the line and the field count when a row is short
            let record = record.map_err(|source| Error::Csv {
                what: path.display().to_string(),
                source,
            })?;
            let line = record.position().map_or(0, |p| p.line());
            let row = record
                .iter()
                .map(str::parse::<f64>)
                .collect::<Result<Vec<_>, _>>()
                .map_err(|source| Error::Number {
                    what: format!("{}:{line}: not a number", path.display()),
                    source,
                })?;
            table.rows.push(row);
        }
        Ok((table, comments))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_exactly() {
        let mut t = Table::new(vec!["time".into(), "x".into()]);
        t.push(vec![0.0, 4.4936417508492273e-07]);
        t.push(vec![0.001, -0.09999979656598432]);
        t.push(vec![1e300, f64::MIN_POSITIVE]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        t.write_csv(&p, &["hello".into()]).unwrap();
        let (back, comments) = Table::read_csv(&p).unwrap();
        assert_eq!(comments, vec!["hello"]);
        assert_eq!(back.columns, t.columns);
        assert_eq!(back.rows, t.rows);
    }
}
