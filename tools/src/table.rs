//! A recorded time series: named columns of `f64`, one row per communication point,
//! written and read as CSV (`#` lines are comments, as in data/reference/).

use anyhow::{bail, Context, Result};
use std::io::{BufRead, BufWriter, Write};
use std::path::Path;

#[derive(Debug, Clone, Default)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// Shortest text that reads back to the same `f64` (the formatter of the XML).
pub use model_description::format_real as fmt_f64;

impl Table {
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            rows: Vec::new(),
        }
    }

    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.rows.push(row);
    }

    pub fn col(&self, name: &str) -> Result<usize> {
        self.columns
            .iter()
            .position(|c| c == name)
            .with_context(|| format!("no column {name}"))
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
                .with_context(|| format!("cannot create {}", path.display()))?,
        );
        for c in comments {
            writeln!(w, "# {c}")?;
        }
        writeln!(w, "{}", self.columns.join(","))?;
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|x| fmt_f64(*x)).collect();
            writeln!(w, "{}", line.join(","))?;
        }
        w.flush()?;
        Ok(())
    }

    /// Reads CSV with a header line; `#` lines are skipped and returned.
    pub fn read_csv(path: &Path) -> Result<(Self, Vec<String>)> {
        let f =
            std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
        let mut comments = Vec::new();
        let mut table: Option<Table> = None;
        for (n, line) in std::io::BufReader::new(f).lines().enumerate() {
            let line = line?;
            if let Some(c) = line.strip_prefix('#') {
                comments.push(c.trim().to_owned());
                continue;
            }
            if line.trim().is_empty() {
                continue;
            }
            match table.as_mut() {
                None => {
                    table = Some(Table::new(
                        line.split(',').map(|s| s.trim().to_owned()).collect(),
                    ))
                }
                Some(t) => {
                    let row = line
                        .split(',')
                        .map(|s| s.trim().parse::<f64>())
                        .collect::<Result<Vec<_>, _>>()
                        .with_context(|| format!("{}:{}: not a number", path.display(), n + 1))?;
                    if row.len() != t.columns.len() {
                        bail!(
                            "{}:{}: {} values for {} columns",
                            path.display(),
                            n + 1,
                            row.len(),
                            t.columns.len()
                        );
                    }
                    t.rows.push(row);
                }
            }
        }
        Ok((
            table.with_context(|| format!("{} has no header", path.display()))?,
            comments,
        ))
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
