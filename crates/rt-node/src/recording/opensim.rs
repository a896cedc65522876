//! OpenSim `.sto` / `.mot` storage files.
//!
//! Header variants accepted, all ended by a line `endheader`:
//! - OpenSim 4: an optional name line, then `version=1`, `nRows=N`, `nColumns=M`,
//!   `inDegrees=yes|no`, `DataType=...`, and any other `key=value` lines;
//! - old SIMM/OpenSim 3 `.mot`: a name line and `datacolumns M`, `datarows N`, `range a b`.
//!
//! Then one line of column names (the first is `time`) and the data rows, tab-separated or,
//! in files without tabs, separated by runs of spaces. `nRows`/`nColumns` (`datarows`/
//! `datacolumns`), when present, must match the table: a shorter table means a cut file.
//!
//! The angle: `elbow_angle_deg` (degrees), else `r_elbow_flex` (OpenSim Arm26's coordinate),
//! in degrees if `inDegrees=yes` and in radians otherwise, as OpenSim's `Storage` assumes.

use std::path::Path;

use super::data::Recording;
use super::error::RecordingError;
use super::timed_columns::{parse_cell, shorten, text_of, AngleColumn, TimedColumns};

/// Angle column in degrees whatever the header says.
const ANGLE_DEG_COLUMN: &str = "elbow_angle_deg";
/// OpenSim Arm26 elbow coordinate (`arm26.osim`), in the unit `inDegrees` states.
const ELBOW_COORDINATE: &str = "r_elbow_flex";

/// Parses a `.sto`/`.mot` file; `path` names it in messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
    let text = text_of(bytes, path)?;
    let header_error = |line: usize, problem: String| RecordingError::TextHeader {
        path: path.to_path_buf(),
        line: line as u64,
        problem,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));

    let mut in_degrees = false;
    let mut declared_rows: Option<(usize, usize)> = None; // (line, count)
    let mut declared_columns: Option<(usize, usize)> = None;
    let mut found_end = false;
    for (line_no, line) in lines.by_ref() {
        let line = line.trim();
        if line.eq_ignore_ascii_case("endheader") {
            found_end = true;
            break;
        }
        let (key, value) = match line.split_once('=') {
            Some((k, v)) => (k.trim(), v.trim()),
            None => match line.split_once(char::is_whitespace) {
                Some((k, v)) if ["datarows", "datacolumns"].contains(&k) => (k, v.trim()),
                _ => continue, // the name line, `range a b`, or free text
            },
        };
        let count = |v: &str| {
            v.parse::<usize>().map_err(|_| {
                header_error(line_no, format!("{key}: `{}` is not a count", shorten(v)))
            })
        };
        match key {
            "inDegrees" => {
                in_degrees = match value {
                    "yes" => true,
                    "no" => false,
                    other => {
                        return Err(header_error(
                            line_no,
                            format!("inDegrees: `{}` is neither yes nor no", shorten(other)),
                        ))
                    }
                }
            }
            "nRows" | "datarows" => declared_rows = Some((line_no, count(value)?)),
            "nColumns" | "datacolumns" => declared_columns = Some((line_no, count(value)?)),
            _ => {}
        }
    }
    if !found_end {
        return Err(header_error(
            text.lines().count().max(1),
            "no `endheader` line".into(),
        ));
    }
    let Some((header_line, names_line)) = lines.by_ref().find(|(_, l)| !l.trim().is_empty()) else {
        return Err(header_error(
            text.lines().count(),
            "no column-name line after `endheader`".into(),
        ));
    };
    let split = |line: &'_ str| -> Vec<String> {
        if line.contains('\t') {
            line.split('\t').map(|c| c.trim().to_string()).collect()
        } else {
            line.split_whitespace().map(str::to_string).collect()
        }
    };
    let columns = split(names_line.trim_end());
    if let Some((line, n)) = declared_columns {
        if n != columns.len() {
            return Err(header_error(
                line,
                format!(
                    "header declares {n} columns, the name line has {}",
                    columns.len()
                ),
            ));
        }
    }

    let find = |columns: &[String], name: &str| columns.iter().position(|c| c == name);
    let mut table = TimedColumns::new(
        path,
        columns,
        header_line as u64,
        &["time", "time_s"],
        |columns| match (
            find(columns, ANGLE_DEG_COLUMN),
            find(columns, ELBOW_COORDINATE),
        ) {
            (Some(index), _) => Some(AngleColumn { index, to_deg: 1.0 }),
            (None, Some(index)) => Some(AngleColumn {
                index,
                to_deg: if in_degrees {
                    1.0
                } else {
                    180.0 / std::f64::consts::PI
                },
            }),
            (None, None) => None,
        },
    )?;
    let mut cells = Vec::new();
    for (line_no, line) in lines {
        let line = line.trim_end();
        if line.trim().is_empty() {
            continue;
        }
        let texts = split(line);
        let columns = table.columns();
        if texts.len() != columns.len() {
            return Err(RecordingError::RowLength {
                path: path.to_path_buf(),
                line: line_no as u64,
                found: texts.len(),
                expected: columns.len(),
            });
        }
        cells.clear();
        for (i, t) in texts.iter().enumerate() {
            let cell = parse_cell(t).map_err(|problem| RecordingError::TextCell {
                path: path.to_path_buf(),
                line: line_no as u64,
                column: i + 1,
                column_name: columns[i].clone(),
                problem,
            })?;
            cells.push(cell);
        }
        table.push_row(line_no as u64, &cells)?;
    }
    if let Some((line, n)) = declared_rows {
        if n != table.rows() {
            return Err(header_error(
                line,
                format!("header declares {n} rows, the table has {}", table.rows()),
            ));
        }
    }
    table.into_recording()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opensim4_header_with_radians_and_tabs() {
        let text = "arm26_states\nversion=1\nnRows=3\nnColumns=3\ninDegrees=no\nendheader\n\
                    time\tr_elbow_flex\tBIClong_emg_v\n0\t0\t0.1\n0.01\t0.5\t0.2\n0.02\t1\t0.3\n";
        let r = parse(text.as_bytes(), Path::new("a.sto")).unwrap();
        assert_eq!(r.emg.labels, ["BIClong_emg_v"]);
        assert!((r.emg.sample_rate_hz - 100.0).abs() < 1e-9);
        let angle = r.angle.unwrap();
        assert!((angle.elbow_angle_deg[2] - 57.29577951308232).abs() < 1e-12);
    }

    #[test]
    fn old_mot_header_with_spaces_and_degrees() {
        let text = "Coordinates\ndatacolumns 3\ndatarows 2\nrange 0 1\nendheader\n\
                    time   r_elbow_flex   other\n  0.0   10.0  1\n  1.0   20.0  2\n";
        let r = parse(text.as_bytes(), Path::new("a.mot")).unwrap();
        // Old .mot files carry no inDegrees: radians, as OpenSim's Storage assumes.
        let angle = r.angle.unwrap();
        assert!((angle.elbow_angle_deg[0] - 572.9577951308232).abs() < 1e-9);
        assert_eq!(r.emg.labels, ["other"]);
    }

    #[test]
    fn a_cut_table_is_reported_against_nrows() {
        let text = "version=1\nnRows=3\ninDegrees=yes\nendheader\ntime\tx\n0\t1\n1\t2\n";
        let e = parse(text.as_bytes(), Path::new("a.sto")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.sto: line 2: header declares 3 rows, the table has 2"
        );
    }
}
