//! BioSPPy / OpenSignals "Simple Text Format": `#` header lines of `key:= value`, then one row
//! per sample, columns separated by whitespace.
//!
//! `Sampling Rate (Hz)` is required; `Labels` (tab- or space-separated) names the columns,
//! else they are `ch1`, `ch2`, …. The format states no unit (the BioSPPy examples hold ADC
//! counts), so the units are `""`. Time 0 is the first sample.

use std::path::Path;

use super::data::{EmgData, Recording};
use super::error::RecordingError;
use super::timed_columns::{parse_cell, shorten, text_of};

/// Parses a Simple Text Format file; `path` names it in messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
    let text = text_of(bytes, path)?;
    let header_error = |line: usize, problem: String| RecordingError::TextHeader {
        path: path.to_path_buf(),
        line: line as u64,
        problem,
    };
    let mut sample_rate_hz = None;
    let mut labels: Option<Vec<String>> = None;
    let mut samples = Vec::new();
    let mut n_columns = None;
    for (index, line) in text.lines().enumerate() {
        let line_no = index + 1;
        if let Some(entry) = line.strip_prefix('#') {
            if let Some((key, value)) = entry.split_once(":=") {
                match key.trim() {
                    "Sampling Rate (Hz)" => {
                        let rate = value
                            .trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|r| r.is_finite() && *r > 0.0);
                        sample_rate_hz = Some(rate.ok_or_else(|| {
                            header_error(
                                line_no,
                                format!(
                                    "sampling rate `{}` is not a positive number",
                                    shorten(value.trim())
                                ),
                            )
                        })?);
                    }
                    "Labels" => {
                        labels = Some(value.split_whitespace().map(str::to_string).collect())
                    }
                    _ => {}
                }
            }
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        let mut found = 0;
        for (column, cell) in line.split_whitespace().enumerate() {
            let column_name = || {
                labels
                    .as_ref()
                    .and_then(|l| l.get(column).cloned())
                    .unwrap_or_else(|| format!("ch{}", column + 1))
            };
            let value = parse_cell(cell)
                .map_err(|problem| RecordingError::TextCell {
                    path: path.to_path_buf(),
                    line: line_no as u64,
                    column: column + 1,
                    column_name: column_name(),
                    problem,
                })?
                .expect("split_whitespace yields no empty cell");
            samples.push(value);
            found += 1;
        }
        let expected = *n_columns.get_or_insert(found);
        if found != expected {
            return Err(RecordingError::RowLength {
                path: path.to_path_buf(),
                line: line_no as u64,
                found,
                expected,
            });
        }
    }
    let sample_rate_hz =
        sample_rate_hz.ok_or_else(|| header_error(1, "no `# Sampling Rate (Hz):=` line".into()))?;
    let n_columns = n_columns.unwrap_or(0);
    let labels = match labels {
        Some(l) if l.len() == n_columns => l,
        _ => (1..=n_columns).map(|c| format!("ch{c}")).collect(),
    };
    Ok(Recording {
        source: path.to_path_buf(),
        emg: EmgData {
            sample_rate_hz,
            units: vec![String::new(); labels.len()],
            labels,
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

    #[test]
    fn header_rate_and_labels_are_read() {
        let text =
            "# Simple Text Format\n# Sampling Rate (Hz):= 500.00\n# Labels:= EMG\n2055.0\n2034\n";
        let r = parse(text.as_bytes(), Path::new("e.txt")).unwrap();
        assert_eq!(r.emg.sample_rate_hz, 500.0);
        assert_eq!(r.emg.labels, ["EMG"]);
        assert_eq!(r.emg.samples, [2055.0, 2034.0]);
    }

    #[test]
    fn a_bad_value_names_line_and_column() {
        let text = "# Sampling Rate (Hz):= 1000\n# Labels:= EMG\n1\n2x\n";
        let e = parse(text.as_bytes(), Path::new("e.txt")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "e.txt: line 4, column 1 (`EMG`): `2x` is not a number"
        );
    }
}
