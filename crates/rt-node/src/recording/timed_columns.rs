//! Column tables with a time column (CSV, OpenSim .sto/.mot) turned into a [`Recording`].
//!
//! Which columns become EMG channels: the `<M>_emg_v` columns (volts) if the table has any,
//! otherwise every numeric column other than time and the angle (unit unknown, `""`).

use std::path::Path;

use super::data::{AngleTrack, EmgData, Recording};
use super::error::RecordingError;

/// Suffix that marks a column as EMG in volts (interfaces.md).
pub(crate) const EMG_SUFFIX: &str = "_emg_v";

/// One parsed data row: its 1-based line number and its cells (`None` = empty).
pub(crate) struct Row {
    pub line: u64,
    pub cells: Vec<Option<f64>>,
}

/// A table as read from the file, before the columns are given meaning.
pub(crate) struct Table<'a> {
    pub path: &'a Path,
    pub columns: Vec<String>,
    /// Line of the column-name header (for a missing-column error).
    pub header_line: u64,
    pub rows: Vec<Row>,
}

/// The column holding the joint angle, and the factor that turns its values into degrees.
pub(crate) struct AngleColumn {
    pub index: usize,
    pub to_deg: f64,
}

/// A uniform time grid may deviate from `t0 + i / fs` by this fraction of a period: enough for
/// times printed with few digits, far too little to hide a dropped or repeated sample.
const TIME_GRID_TOLERANCE_PERIODS: f64 = 0.25;

impl Table<'_> {
    /// Index of the column with this exact name, or an error naming the header line.
    pub fn require(&self, name: &str) -> Result<usize, RecordingError> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| RecordingError::MissingColumn {
                path: self.path.to_path_buf(),
                line: self.header_line,
                column: name.to_string(),
            })
    }

    fn cell_error(&self, line: u64, column: usize, problem: &str) -> RecordingError {
        RecordingError::TextCell {
            path: self.path.to_path_buf(),
            line,
            column: column + 1,
            column_name: self.columns[column].clone(),
            problem: problem.to_string(),
        }
    }

    /// Builds the recording: EMG on the uniform grid of the time column, the angle where its
    /// cell is not empty.
    pub fn into_recording(
        self,
        time_index: usize,
        angle: Option<AngleColumn>,
    ) -> Result<Recording, RecordingError> {
        let angle_index = angle.as_ref().map(|a| a.index);
        let is_data = |i: &usize| *i != time_index && Some(*i) != angle_index;
        let emg_columns: Vec<usize> = (0..self.columns.len())
            .filter(is_data)
            .filter(|&i| self.columns[i].ends_with(EMG_SUFFIX))
            .collect();
        let (channels, unit) = if emg_columns.is_empty() {
            ((0..self.columns.len()).filter(is_data).collect(), "")
        } else {
            (emg_columns, "V")
        };

        let mut times_s = Vec::with_capacity(self.rows.len());
        let mut samples = Vec::with_capacity(self.rows.len() * channels.len());
        let mut track = AngleTrack {
            source_label: angle_index.map_or(String::new(), |i| self.columns[i].clone()),
            times_s: Vec::new(),
            elbow_angle_deg: Vec::new(),
        };
        for row in &self.rows {
            let cell = |i: usize| row.cells.get(i).copied().flatten();
            let t = cell(time_index)
                .ok_or_else(|| self.cell_error(row.line, time_index, "empty time"))?;
            times_s.push(t);
            for &c in &channels {
                samples.push(cell(c).ok_or_else(|| self.cell_error(row.line, c, "empty cell"))?);
            }
            if let Some(a) = &angle {
                if let Some(value) = cell(a.index).filter(|v| v.is_finite()) {
                    if track.times_s.last().is_some_and(|&last| t <= last) {
                        return Err(self.cell_error(
                            row.line,
                            time_index,
                            "time does not increase",
                        ));
                    }
                    track.times_s.push(t);
                    track.elbow_angle_deg.push(value * a.to_deg);
                }
            }
        }
        let sample_rate_hz = self.uniform_rate(&times_s, time_index)?;
        Ok(Recording {
            source: self.path.to_path_buf(),
            emg: EmgData {
                sample_rate_hz,
                labels: channels.iter().map(|&i| self.columns[i].clone()).collect(),
                units: vec![unit.to_string(); channels.len()],
                t0_s: times_s.first().copied().unwrap_or(0.0),
                samples,
            },
            angle: angle.map(|_| track).filter(|t| !t.times_s.is_empty()),
            warnings: Vec::new(),
        })
    }

    /// The sample rate of a uniform time column, or an error naming the first row off the grid.
    fn uniform_rate(&self, times_s: &[f64], time_index: usize) -> Result<f64, RecordingError> {
        let (Some(&t0), Some(&t_last)) = (times_s.first(), times_s.last()) else {
            return Err(RecordingError::NoSamples {
                path: self.path.to_path_buf(),
            });
        };
        let first_line = self.rows[0].line;
        if times_s.len() < 2 {
            return Err(self.cell_error(
                first_line,
                time_index,
                "one row only: the sample rate is unknown",
            ));
        }
        let period_s = (t_last - t0) / (times_s.len() - 1) as f64;
        let sample_rate_hz = 1.0 / period_s;
        if !(period_s > 0.0 && sample_rate_hz.is_finite()) {
            return Err(self.cell_error(first_line, time_index, "time does not increase"));
        }
        for (i, (&t, row)) in times_s.iter().zip(&self.rows).enumerate() {
            let expected_s = t0 + i as f64 * period_s;
            let on_grid = (t - expected_s).abs() <= TIME_GRID_TOLERANCE_PERIODS * period_s;
            if !on_grid {
                return Err(RecordingError::NonUniformTime {
                    path: self.path.to_path_buf(),
                    line: row.line,
                    time_s: t,
                    expected_s,
                    sample_rate_hz,
                });
            }
        }
        Ok(sample_rate_hz)
    }
}

/// 1-based line numbers of csv records, counted forward once. (The csv crate's own line count
/// falls behind after CRLF line ends, as in Vicon Nexus exports, and after blank lines.)
pub(crate) struct LineCounter<'a> {
    bytes: &'a [u8],
    offset: usize,
    line: u64,
}

impl<'a> LineCounter<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            offset: 0,
            line: 1,
        }
    }

    /// The line of the record that the csv crate says starts at `byte`. Its position points at
    /// the line end before the record (and before any skipped blank lines), so line ends are
    /// stepped over first.
    pub fn line_at(&mut self, byte: u64) -> u64 {
        let mut target =
            usize::try_from(byte).map_or(self.bytes.len(), |b| b.min(self.bytes.len()));
        while self
            .bytes
            .get(target)
            .is_some_and(|b| matches!(b, b'\r' | b'\n'))
        {
            target += 1;
        }
        if target < self.offset {
            (self.offset, self.line) = (0, 1);
        }
        self.line += self.bytes[self.offset..target]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64;
        self.offset = target;
        self.line
    }
}

/// A csv-crate error as a one-line error naming the line.
pub(crate) fn csv_error(path: &Path, lines: &mut LineCounter, e: csv::Error) -> RecordingError {
    RecordingError::TextHeader {
        path: path.to_path_buf(),
        line: e.position().map_or(1, |p| lines.line_at(p.byte())),
        problem: format!("bad CSV: {e}"),
    }
}

/// Parses one text cell: empty (after trimming) is `None`, anything else must be a number.
pub(crate) fn parse_cell(text: &str) -> Result<Option<f64>, String> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    text.parse::<f64>()
        .map(Some)
        .map_err(|_| format!("`{}` is not a number", shorten(text)))
}

/// At most 40 characters of a bad cell, so that an error stays one short line.
pub(crate) fn shorten(text: &str) -> String {
    let mut s: String = text.chars().take(40).collect();
    if s.len() < text.len() {
        s.push('…');
    }
    s.replace(['\n', '\r'], " ")
}

/// Text of a file as UTF-8, or an error naming the first bad line.
pub(crate) fn text_of<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str, RecordingError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64
            + 1;
        RecordingError::TextHeader {
            path: path.to_path_buf(),
            line,
            problem: "not UTF-8 text".into(),
        }
    })
}
