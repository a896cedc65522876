//! Numeric columns of a CSV file, picked by header name: the input of `simulate` and the
//! reference of `validate`. Other columns are ignored; every error names the file, the line and
//! the column.

use std::path::{Path, PathBuf};

use crate::input_file::{self, InputFileError};

/// Why the wanted columns could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ColumnsError {
    #[error(transparent)]
    Input(#[from] InputFileError),
    #[error("{path}: cannot read: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: missing column `{column}`")]
    MissingColumn { path: PathBuf, column: String },
    #[error("{path}, line {line}, column `{column}`: `{cell}` is not a number")]
    NotANumber {
        path: PathBuf,
        line: u64,
        column: String,
        cell: String,
    },
    #[error("{path}, line {line}: {message}")]
    BadRow {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: no data rows")]
    Empty { path: PathBuf },
}

/// The wanted columns, in the order asked for, plus the file line of each row.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    pub path: PathBuf,
    pub names: Vec<String>,
    pub values: Vec<Vec<f64>>,
    /// 1-based file line of each row (the header is line 1).
    pub lines: Vec<u64>,
}

impl Columns {
    /// Reads `wanted` from `path`; fails on a missing column, a short row or a cell that is not a
    /// number (`NaN` and `inf` parse; callers that need finite values check them with
    /// [`Columns::require_finite`]).
    pub fn read(path: &Path, wanted: &[&str]) -> Result<Self, ColumnsError> {
        Self::parse(&input_file::read(path)?, path, wanted)
    }

    /// [`Columns::read`] of a file already in memory; `path` names it in messages.
    pub fn parse(bytes: &[u8], path: &Path, wanted: &[&str]) -> Result<Self, ColumnsError> {
        let mut reader = csv_reader(bytes);
        let header = header_record(&mut reader, path)?;
        let index: Vec<usize> = wanted
            .iter()
            .map(|name| {
                header
                    .iter()
                    .position(|h| h == *name)
                    .ok_or_else(|| ColumnsError::MissingColumn {
                        path: path.to_path_buf(),
                        column: name.to_string(),
                    })
            })
            .collect::<Result<_, _>>()?;
        let mut values = vec![Vec::new(); wanted.len()];
        let mut lines = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                ColumnsError::BadRow {
                    path: path.to_path_buf(),
                    line,
                    message: e.to_string(),
                }
            })?;
            let line = record.position().map_or(0, |p| p.line());
            for (k, &i) in index.iter().enumerate() {
                let cell = record.get(i).unwrap_or("");
                let v = cell.parse::<f64>().map_err(|_| ColumnsError::NotANumber {
                    path: path.to_path_buf(),
                    line,
                    column: wanted[k].to_string(),
                    cell: cell.to_string(),
                })?;
                values[k].push(v);
            }
            lines.push(line);
        }
        if lines.is_empty() {
            return Err(ColumnsError::Empty {
                path: path.to_path_buf(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            names: wanted.iter().map(|s| s.to_string()).collect(),
            values,
            lines,
        })
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }

    /// The column asked for as `wanted[k]`.
    pub fn column(&self, k: usize) -> &[f64] {
        &self.values[k]
    }

    /// Fails on the first NaN or infinite value of column `k`, naming its line.
    pub fn require_finite(&self, k: usize) -> Result<(), ColumnsError> {
        match self.values[k].iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(row) => Err(ColumnsError::NotANumber {
                path: self.path.clone(),
                line: self.lines[row],
                column: self.names[k].clone(),
                cell: self.values[k][row].to_string(),
            }),
        }
    }
}

/// The header's names of a CSV file in memory; `path` names it in messages.
pub fn header_names(bytes: &[u8], path: &Path) -> Result<Vec<String>, ColumnsError> {
    let header = header_record(&mut csv_reader(bytes), path)?;
    Ok(header.iter().map(str::to_string).collect())
}

fn csv_reader(bytes: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes)
}

fn header_record(
    reader: &mut csv::Reader<&[u8]>,
    path: &Path,
) -> Result<csv::StringRecord, ColumnsError> {
    reader.headers().cloned().map_err(|e| ColumnsError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let path = std::env::temp_dir().join(format!("table-{}-{name}.csv", std::process::id()));
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn picks_columns_by_name_in_the_order_asked() {
        let p = write("ok", "a,b,c\n1,2,3\n4,5,6\n");
        let t = Columns::read(&p, &["c", "a"]).unwrap();
        assert_eq!(t.column(0), [3.0, 6.0]);
        assert_eq!(t.column(1), [1.0, 4.0]);
        assert_eq!(t.lines, [2, 3]);
    }

    #[test]
    fn a_missing_column_is_named() {
        let p = write("missing", "a,b\n1,2\n");
        let e = Columns::read(&p, &["a", "zz"]).unwrap_err().to_string();
        assert!(
            e.contains("missing column `zz`") && e.contains(".csv"),
            "{e}"
        );
    }

    #[test]
    fn a_bad_cell_names_line_and_column() {
        let p = write("cell", "a,b\n1,2\n3,x7\n");
        let e = Columns::read(&p, &["a", "b"]).unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("`b`") && e.contains("x7"),
            "{e}"
        );
    }

    #[test]
    fn a_short_row_names_its_line() {
        let p = write("short", "a,b\n1,2\n3\n");
        let e = Columns::read(&p, &["a"]).unwrap_err().to_string();
        assert!(e.contains("line 3"), "{e}");
    }

    #[test]
    fn nan_parses_but_fails_the_finite_check_with_its_line() {
        let p = write("nan", "a\n1\nNaN\n");
        let t = Columns::read(&p, &["a"]).unwrap();
        let e = t.require_finite(0).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("NaN"), "{e}");
    }

    #[test]
    fn an_unreadable_file_is_named() {
        let e = Columns::read(Path::new("/nonexistent/x.csv"), &["a"])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("/nonexistent/x.csv: cannot read"), "{e}");
    }
}
