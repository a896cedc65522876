//! CSV recordings as interfaces.md defines them: a header row, `time_s`, optional
//! `elbow_angle_deg`, and one `<M>_emg_v` column per channel (volts).
//!
//! Without any `<M>_emg_v` column every other numeric column becomes a channel (unit unknown).
//! An empty `elbow_angle_deg` cell is a gap in the angle; an empty EMG cell is an error.

use std::io::Read;
use std::path::Path;

use super::data::Recording;
use super::error::RecordingError;
use super::timed_columns::{csv_error, parse_cell, AngleColumn, LineCounter, TimedColumns};

/// Name of the time column, in seconds.
pub const TIME_COLUMN: &str = "time_s";
/// Name of the optional angle column, in degrees.
pub const ANGLE_COLUMN: &str = "elbow_angle_deg";

/// Parses a CSV recording held in memory; `path` names it in messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
    parse_stream(bytes, path)
}

/// Parses a CSV recording as it is read, holding only its numbers; `path` names it in messages.
pub fn parse_stream(source: impl Read, path: &Path) -> Result<Recording, RecordingError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(LineCounter::new(source));
    let headers = reader.headers().map(|h| {
        h.iter()
            .map(|h| h.trim_start_matches('\u{feff}').to_string())
            .collect::<Vec<String>>()
    });
    let columns = match headers {
        Ok(columns) => columns,
        Err(e) => return Err(csv_error(path, reader.get_mut(), e)),
    };
    let mut table = TimedColumns::new(path, columns, 1, &[TIME_COLUMN], |columns| {
        columns
            .iter()
            .position(|c| c == ANGLE_COLUMN)
            .map(|index| AngleColumn { index, to_deg: 1.0 })
    })?;
    let mut record = csv::StringRecord::new();
    let mut cells = Vec::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(csv_error(path, reader.get_mut(), e)),
        }
        let line = reader
            .get_mut()
            .line_at(record.position().map_or(0, |p| p.byte()));
        let columns = table.columns();
        if record.len() != columns.len() {
            return Err(RecordingError::RowLength {
                path: path.to_path_buf(),
                line,
                found: record.len(),
                expected: columns.len(),
            });
        }
        cells.clear();
        for (i, text) in record.iter().enumerate() {
            let cell = parse_cell(text).map_err(|problem| RecordingError::TextCell {
                path: path.to_path_buf(),
                line,
                column: i + 1,
                column_name: columns[i].clone(),
                problem,
            })?;
            cells.push(cell);
        }
        table.push_row(line, &cells)?;
    }
    table.into_recording()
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

    /// A reader that hands out at most 3 bytes per read, so records and line ends straddle
    /// reads as they do at the csv crate's buffer boundary in a large file.
    struct Trickle<'a>(&'a [u8]);

    impl Read for Trickle<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = buf.len().min(3).min(self.0.len());
            buf[..n].copy_from_slice(&self.0[..n]);
            self.0 = &self.0[n..];
            Ok(n)
        }
    }

    #[test]
    fn a_stream_gives_the_lines_and_values_of_the_same_bytes_in_memory() {
        let text = "time_s,x_emg_v\r\n0,1\r\n\r\n0.001,2\r\n0.002,x\r\n";
        let path = Path::new("t.csv");
        let streamed = parse_stream(Trickle(text.as_bytes()), path).unwrap_err();
        assert_eq!(
            streamed.to_string(),
            parse_str(text).unwrap_err().to_string()
        );
        assert!(
            streamed.to_string().contains("line 5, column 2"),
            "{streamed}"
        );
        let good = "time_s,x_emg_v\n0,1\n0.001,2\n";
        assert_eq!(
            parse_stream(Trickle(good.as_bytes()), path).unwrap(),
            parse_str(good).unwrap()
        );
    }

    #[test]
    fn a_short_row_is_an_error_naming_its_line() {
        let e = parse_str("time_s,x_emg_v\n0,1\n0.001\n").unwrap_err();
        assert_eq!(e.to_string(), "t.csv: line 3: 1 cells, expected 2");
        let e = parse_str("time_s,x_emg_v\r\n0,1\r\n0.001,1\r\n\r\n0.002\r\n").unwrap_err();
        assert_eq!(e.to_string(), "t.csv: line 5: 1 cells, expected 2");
    }
}
