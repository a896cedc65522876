//! CSV recordings as interfaces.md defines them: a header row, `time_s`, optional
//! `elbow_angle_deg`, and one `<M>_emg_v` column per channel (volts).
//!
//! Without any `<M>_emg_v` column every other numeric column becomes a channel (unit unknown).
//! An empty `elbow_angle_deg` cell is a gap in the angle; an empty EMG cell is an error.

use std::path::Path;

use super::data::Recording;
use super::error::RecordingError;
use super::timed_columns::{csv_error, parse_cell, AngleColumn, LineCounter, Row, Table};

/// Name of the time column, in seconds.
pub const TIME_COLUMN: &str = "time_s";
/// Name of the optional angle column, in degrees.
pub const ANGLE_COLUMN: &str = "elbow_angle_deg";

/// Parses a CSV recording; `path` names it in messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
    let mut lines = LineCounter::new(bytes);

    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let columns: Vec<String> = reader
        .headers()
        .map_err(|e| csv_error(path, &mut lines, e))?
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').to_string())
        .collect();
    let mut rows = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(csv_error(path, &mut lines, e)),
        }
        let line = lines.line_at(record.position().map_or(0, |p| p.byte()));
        if record.len() != columns.len() {
            return Err(RecordingError::RowLength {
                path: path.to_path_buf(),
                line,
                found: record.len(),
                expected: columns.len(),
            });
        }
        let cells = record
            .iter()
            .enumerate()
            .map(|(i, text)| {
                parse_cell(text).map_err(|problem| RecordingError::TextCell {
                    path: path.to_path_buf(),
                    line,
                    column: i + 1,
                    column_name: columns[i].clone(),
                    problem,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(Row { line, cells });
    }
    let table = Table {
        path,
        columns,
        header_line: 1,
        rows,
    };
    let time_index = table.require(TIME_COLUMN)?;
    let angle = table
        .columns
        .iter()
        .position(|c| c == ANGLE_COLUMN)
        .map(|index| AngleColumn { index, to_deg: 1.0 });
    table.into_recording(time_index, angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str) -> Result<Recording, RecordingError> {
        parse(text.as_bytes(), Path::new("t.csv"))
    }

    #[test]
    fn emg_columns_angle_and_rate_are_read() {
        let r = parse_str(
            "time_s,elbow_angle_deg,BIClong_emg_v,TRIlong_emg_v,note\n\
             1.000,10,0.001,-0.002,5\n1.001,,0.003,0.004,6\n1.002,30,0.005,0.006,7\n",
        )
        .unwrap();
        assert_eq!(r.emg.labels, ["BIClong_emg_v", "TRIlong_emg_v"]);
        assert_eq!(r.emg.units, ["V", "V"]);
        assert!((r.emg.sample_rate_hz - 1000.0).abs() < 1e-6);
        assert_eq!(r.emg.t0_s, 1.0);
        assert_eq!(r.emg.samples, [0.001, -0.002, 0.003, 0.004, 0.005, 0.006]);
        let angle = r.angle.unwrap();
        assert_eq!(angle.times_s, [1.0, 1.002]);
        assert!((angle.elbow_angle_deg_at(1.001).unwrap() - 20.0).abs() < 1e-9);
    }

    #[test]
    fn without_emg_columns_every_numeric_column_is_a_channel() {
        let r = parse_str("time_s,a,b\n0,1,2\n0.5,3,4\n").unwrap();
        assert_eq!(r.emg.labels, ["a", "b"]);
        assert_eq!(r.emg.units, ["", ""]);
        assert_eq!(r.emg.sample_rate_hz, 2.0);
        assert!(r.angle.is_none());
    }

    #[test]
    fn a_skipped_row_is_an_error_naming_its_line() {
        let e = parse_str("time_s,x_emg_v\n0,1\n0.001,1\n0.003,1\n0.004,1\n").unwrap_err();
        assert!(e.to_string().contains("line 4"), "{e}");
    }

    #[test]
    fn a_short_row_is_an_error_naming_its_line() {
        let e = parse_str("time_s,x_emg_v\n0,1\n0.001\n").unwrap_err();
        assert_eq!(e.to_string(), "t.csv: line 3: 1 cells, expected 2");
        let e = parse_str("time_s,x_emg_v\r\n0,1\r\n0.001,1\r\n\r\n0.002\r\n").unwrap_err();
        assert_eq!(e.to_string(), "t.csv: line 5: 1 cells, expected 2");
    }
}
