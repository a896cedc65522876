//! UCI "EMG dataset in Lower Limb" text files (Sanchez & Sotelo; copy in pyemgpipeline).
//!
//! Header: `File Name: …`, then one `Channel k: 'name', N values, engineering units: U, …` line
//! per column, then a blank line; data rows are tab-separated. Channels in mV are converted to
//! volts. The first channel in `deg` (the knee goniometer) becomes the [`AngleTrack`], so the
//! track holds a knee angle for these files.
//!
//! Rate: `to N samples per second` in a channel line if present, else 1000 Hz, the rate of the
//! UCI dataset description (the 3A files state none).
//!
//! Empty cells: rows whose EMG cells are empty may only come at the end (5Nmar has 17 with an
//! angle only, and every file ends with an all-empty row); they are left out of the EMG, their
//! angle is kept, and a [`LoadWarning`] says so. An empty cell before the last complete row is an
//! error.

use std::path::Path;

use super::data::{volts_per_unit, AngleTrack, EmgData, LoadWarning, Recording};
use super::error::RecordingError;
use super::timed_columns::{parse_cell, shorten, text_of};

/// The dataset's sample rate (UCI description), used when no header line states one.
const DEFAULT_RATE_HZ: f64 = 1000.0;

struct Channel {
    name: String,
    unit: String,
}

/// Parses a UCI lower-limb text file; `path` names it in messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
    let text = text_of(bytes, path)?;
    let header_error = |line: usize, problem: String| RecordingError::TextHeader {
        path: path.to_path_buf(),
        line: line as u64,
        problem,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    match lines.next() {
        Some((_, l)) if l.starts_with("File Name:") => {}
        _ => return Err(header_error(1, "first line is not `File Name: …`".into())),
    }
    let mut channels = Vec::new();
    let mut sample_rate_hz = DEFAULT_RATE_HZ;
    for (line_no, line) in lines.by_ref() {
        if line.trim().is_empty() {
            break;
        }
        let (channel, rate) =
            parse_channel_line(line).map_err(|problem| header_error(line_no, problem))?;
        if let Some(rate) = rate {
            sample_rate_hz = rate;
        }
        channels.push(channel);
    }
    if channels.is_empty() {
        return Err(header_error(2, "no `Channel k:` lines".into()));
    }
    let angle_column = channels.iter().position(|c| c.unit == "deg");
    let emg_columns: Vec<usize> = (0..channels.len())
        .filter(|&c| Some(c) != angle_column)
        .collect();
    let factors: Vec<f64> = emg_columns
        .iter()
        .map(|&c| volts_per_unit(&channels[c].unit).unwrap_or(1.0))
        .collect();

    let mut samples = Vec::new();
    let mut n_emg_rows = 0usize;
    let mut angle = AngleTrack {
        source_label: angle_column.map_or(String::new(), |c| channels[c].name.clone()),
        times_s: Vec::new(),
        elbow_angle_deg: Vec::new(),
    };
    let mut first_row_without_emg: Option<(usize, usize)> = None; // (line, row index)
    for (row_index, (line_no, line)) in lines.enumerate() {
        let texts: Vec<&str> = line.split('\t').collect();
        if texts.len() != channels.len() {
            return Err(RecordingError::RowLength {
                path: path.to_path_buf(),
                line: line_no as u64,
                found: texts.len(),
                expected: channels.len(),
            });
        }
        let mut cells = Vec::with_capacity(texts.len());
        for (c, t) in texts.iter().enumerate() {
            cells.push(
                parse_cell(t)
                    .map_err(|problem| cell_error(path, line_no, c, &channels, problem))?,
            );
        }
        if let Some(value) = angle_column.and_then(|c| cells[c]) {
            angle.times_s.push(row_index as f64 / sample_rate_hz);
            angle.elbow_angle_deg.push(value);
        }
        let emg_present = emg_columns.iter().filter(|&&c| cells[c].is_some()).count();
        if emg_present == 0 {
            first_row_without_emg.get_or_insert((line_no, row_index));
            continue;
        }
        if let Some((first_line, _)) = first_row_without_emg {
            return Err(cell_error(
                path,
                first_line,
                emg_columns[0],
                &channels,
                format!("empty EMG cells before the complete row at line {line_no}"),
            ));
        }
        for (&c, factor) in emg_columns.iter().zip(&factors) {
            let value = cells[c]
                .ok_or_else(|| cell_error(path, line_no, c, &channels, "empty cell".into()))?;
            samples.push(value * factor);
        }
        n_emg_rows += 1;
    }
    let mut warnings = Vec::new();
    if let Some((first_line, first_index)) = first_row_without_emg {
        let rows = angle
            .times_s
            .iter()
            .filter(|&&t| t >= first_index as f64 / sample_rate_hz)
            .count();
        // The one all-empty last row of every file is not worth a warning; rows with an angle are.
        if rows > 0 {
            warnings.push(LoadWarning::TrailingRowsWithoutEmg {
                first_line: first_line as u64,
                rows,
            });
        }
    }
    debug_assert_eq!(samples.len(), n_emg_rows * emg_columns.len());
    Ok(Recording {
        source: path.to_path_buf(),
        emg: EmgData {
            sample_rate_hz,
            labels: emg_columns
                .iter()
                .map(|&c| channels[c].name.clone())
                .collect(),
            units: emg_columns
                .iter()
                .map(|&c| {
                    let unit = &channels[c].unit;
                    if volts_per_unit(unit).is_some() {
                        "V".to_string()
                    } else {
                        unit.clone()
                    }
                })
                .collect(),
            t0_s: 0.0,
            samples,
        },
        angle: Some(angle).filter(|a| !a.times_s.is_empty()),
        warnings,
    })
}

fn cell_error(
    path: &Path,
    line: usize,
    column: usize,
    channels: &[Channel],
    problem: String,
) -> RecordingError {
    RecordingError::TextCell {
        path: path.to_path_buf(),
        line: line as u64,
        column: column + 1,
        column_name: channels[column].name.clone(),
        problem,
    }
}

/// `Channel 4: 'Recto Femoral', 43665 values, engineering units: mV, no filters.` → name, unit,
/// and the rate if the line says `to N samples per second`.
fn parse_channel_line(line: &str) -> Result<(Channel, Option<f64>), String> {
    if !line.starts_with("Channel ") {
        return Err(format!(
            "expected `Channel k: …`, found `{}`",
            shorten(line)
        ));
    }
    let name = line
        .split('\'')
        .nth(1)
        .filter(|_| line.matches('\'').count() >= 2)
        .ok_or_else(|| "channel name is not quoted".to_string())?;
    let unit = line
        .split_once("engineering units:")
        .and_then(|(_, rest)| rest.split(',').next())
        .map(|u| u.trim().trim_end_matches('.').to_string())
        .ok_or_else(|| "no `engineering units:`".to_string())?;
    let rate = match line.split_once(" to ") {
        Some((_, rest)) if rest.contains("samples per second") => {
            let number = rest.split_whitespace().next().unwrap_or("");
            Some(
                number
                    .parse::<f64>()
                    .ok()
                    .filter(|r| r.is_finite() && *r > 0.0)
                    .ok_or_else(|| {
                        format!("rate `{}` is not a positive number", shorten(number))
                    })?,
            )
        }
        _ => None,
    };
    Ok((
        Channel {
            name: name.to_string(),
            unit,
        },
        rate,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "File Name: x.log\n\
        Channel 1: 'RF', 3 values, engineering units: mV, no filters.\n\
        Channel 2: 'FX', 1 values, engineering units: deg, no filters, extrapolated from 50 to 1000 samples per second.\n\n";

    #[test]
    fn trailing_rows_keep_their_angle_and_leave_the_emg() {
        let text = format!("{HEAD}1\t10\n2\t11\n\t12\n\t\n");
        let r = parse(text.as_bytes(), Path::new("u.txt")).unwrap();
        assert_eq!(r.emg.samples, [0.001, 0.002]);
        assert_eq!(r.emg.units, ["V"]);
        let angle = r.angle.unwrap();
        assert_eq!(angle.elbow_angle_deg, [10.0, 11.0, 12.0]);
        assert_eq!(angle.times_s[2], 0.002);
        assert_eq!(
            r.warnings,
            [LoadWarning::TrailingRowsWithoutEmg {
                first_line: 7,
                rows: 1
            }]
        );
    }

    #[test]
    fn an_empty_cell_before_complete_rows_is_an_error() {
        let text = format!("{HEAD}1\t10\n\t11\n3\t12\n");
        let e = parse(text.as_bytes(), Path::new("u.txt")).unwrap_err();
        assert!(
            e.to_string().starts_with("u.txt: line 6, column 1 (`RF`)"),
            "{e}"
        );
    }
}
