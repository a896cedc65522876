//! Vicon Nexus CSV export, `Devices` section (analog channels), e.g. the `analogs.csv` twin of
//! the pyomeca C3D.
//!
//! Layout: `Devices`, the analog rate, a row of device names, a row of channel names starting
//! `Frame, Sub Frame`, a row of units, then one row per analog sample until a blank line
//! (where a `Trajectories` section may follow; it is not read). Time 0 is the first row, as for
//! C3D files. Values in mV or µV are converted to volts.

use std::path::Path;

use super::data::{volts_per_unit, EmgData, Recording};
use super::error::RecordingError;
use super::timed_columns::{csv_error, parse_cell, shorten, LineCounter};

/// Parses the `Devices` section of a Nexus CSV export; `path` names it in messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
    let header_error = |line: u64, problem: String| RecordingError::TextHeader {
        path: path.to_path_buf(),
        line,
        problem,
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(LineCounter::new(bytes));
    let mut record = csv::StringRecord::new();
    // The next row and its line, or at the end of the file `Err` with the last line.
    let mut next_row = || -> Result<Result<(u64, csv::StringRecord), u64>, RecordingError> {
        match reader.read_record(&mut record) {
            Ok(true) => {
                let byte = record.position().map_or(0, |p| p.byte());
                Ok(Ok((reader.get_mut().line_at(byte), record.clone())))
            }
            Ok(false) => Ok(Err(reader.get_mut().line_at(u64::MAX))),
            Err(e) => Err(csv_error(path, reader.get_mut(), e)),
        }
    };
    let mut header_row = |expect: &str| {
        next_row()?.map_err(|last_line| {
            header_error(last_line, format!("file ends before the {expect} row"))
        })
    };
    let (line, devices) = header_row("Devices")?;
    if devices.get(0).map(|s| s.trim_start_matches('\u{feff}')) != Some("Devices") {
        return Err(header_error(line, "first row is not `Devices`".into()));
    }
    let (line, rate_row) = header_row("rate")?;
    let rate_text = rate_row.get(0).unwrap_or("");
    let sample_rate_hz = rate_text
        .parse::<f64>()
        .ok()
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| {
            header_error(
                line,
                format!(
                    "analog rate `{}` is not a positive number",
                    shorten(rate_text)
                ),
            )
        })?;
    header_row("device-name")?;
    let (names_line, names) = header_row("channel-name")?;
    if names.get(0) != Some("Frame") || names.get(1) != Some("Sub Frame") {
        return Err(header_error(
            names_line,
            "channel-name row does not start `Frame,Sub Frame`".into(),
        ));
    }
    let labels: Vec<String> = names.iter().skip(2).map(str::to_string).collect();
    let (_, units_row) = header_row("units")?;
    let mut units = Vec::with_capacity(labels.len());
    let mut factors = Vec::with_capacity(labels.len());
    for c in 0..labels.len() {
        let unit = units_row.get(c + 2).unwrap_or("");
        let factor = volts_per_unit(unit);
        units.push(if factor.is_some() { "V" } else { unit }.to_string());
        factors.push(factor.unwrap_or(1.0));
    }

    let mut samples = Vec::new();
    let mut previous: Option<(f64, f64)> = None; // (frame, sub frame)
    while let Ok((line, record)) = next_row()? {
        // A row of empty cells, or a section title such as `Trajectories`, ends the section
        // (the csv crate skips blank lines).
        let is_title = record.len() == 1 && parse_cell(&record[0]).is_err();
        if is_title || record.iter().all(str::is_empty) {
            break;
        }
        if record.len() != names.len() {
            return Err(RecordingError::RowLength {
                path: path.to_path_buf(),
                line,
                found: record.len(),
                expected: names.len(),
            });
        }
        let mut cells = record.iter().enumerate().map(|(i, text)| {
            let name = names.get(i).unwrap_or("");
            let cell_error = |problem: String| RecordingError::TextCell {
                path: path.to_path_buf(),
                line,
                column: i + 1,
                column_name: name.to_string(),
                problem,
            };
            parse_cell(text)
                .map_err(cell_error)?
                .ok_or_else(|| cell_error("empty cell".into()))
        });
        let frame = cells.next().expect("row length checked")?;
        let sub_frame = cells.next().expect("row length checked")?;
        let follows = match previous {
            None => true,
            Some((f, s)) => {
                (frame == f && sub_frame == s + 1.0) || (frame == f + 1.0 && sub_frame == 0.0)
            }
        };
        if !follows {
            return Err(RecordingError::TextCell {
                path: path.to_path_buf(),
                line,
                column: 1,
                column_name: "Frame".into(),
                problem: format!(
                    "frame {frame} sub frame {sub_frame} does not follow the previous row"
                ),
            });
        }
        previous = Some((frame, sub_frame));
        for (value, factor) in cells.zip(&factors) {
            samples.push(value? * factor);
        }
    }
    Ok(Recording {
        source: path.to_path_buf(),
        emg: EmgData {
            sample_rate_hz,
            labels,
            units,
            t0_s: 0.0,
            samples,
        },
        angle: None,
        warnings: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str =
        "Devices,,,\r\n2000,,,\r\n,,Dev A,Dev B\r\nFrame,Sub Frame,EMG1,EMG2\r\n,,V,mV\r\n";

    #[test]
    fn reads_devices_section_and_converts_mv() {
        let text = format!("{HEAD}1,0,0.5,2\r\n1,1,0.25,4\r\n\r\nTrajectories\r\n");
        let r = parse(text.as_bytes(), Path::new("n.csv")).unwrap();
        assert_eq!(r.emg.labels, ["EMG1", "EMG2"]);
        assert_eq!(r.emg.units, ["V", "V"]);
        assert_eq!(r.emg.sample_rate_hz, 2000.0);
        assert_eq!(r.emg.samples, [0.5, 0.002, 0.25, 0.004]);
    }

    #[test]
    fn a_skipped_sub_frame_names_the_line() {
        let text = format!("{HEAD}1,0,0.5,2\r\n1,2,0.25,4\r\n");
        let e = parse(text.as_bytes(), Path::new("n.csv")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("n.csv: line 7, column 1 (`Frame`)"),
            "{e}"
        );
    }
}
