//! Column tables with a time column (CSV, OpenSim .sto/.mot) turned into a [`Recording`].
//!
//! Which columns become EMG channels: the `<M>_emg_v` columns (volts) if the table has any,
//! otherwise every numeric column other than time and the angle (unit unknown, `""`).

use std::collections::VecDeque;
use std::io::Read;
use std::path::Path;

use super::data::{AngleTrack, EmgData, Recording};
use super::error::RecordingError;

/// Suffix that marks a column as EMG in volts (interfaces.md).
pub(crate) const EMG_SUFFIX: &str = "_emg_v";

/// The column holding the joint angle, and the factor that turns its values into degrees.
pub(crate) struct AngleColumn {
    pub index: usize,
    pub to_deg: f64,
}

/// A uniform time grid may deviate from `t0 + i / fs` by this fraction of a period: enough for
/// times printed with few digits, far too little to hide a dropped or repeated sample.
const TIME_GRID_TOLERANCE_PERIODS: f64 = 0.25;

/// A table with a time column, turned into a [`Recording`] row by row as it is read, so that
/// only the numbers in use are held, never the text or a row of cells per line.
pub(crate) struct TimedColumns<'a> {
    path: &'a Path,
    columns: Vec<String>,
    time_index: usize,
    angle: Option<AngleColumn>,
    /// The table columns that become EMG channels, in order.
    channels: Vec<usize>,
    unit: &'static str,
    times_s: Vec<f64>,
    /// Line of each row, for an error about its time found only at the end.
    lines: Vec<u64>,
    samples: Vec<f64>,
    track: AngleTrack,
}

impl<'a> TimedColumns<'a> {
    /// A table of these columns; the time column must be among them (else an error naming the
    /// header line).
    pub fn new(
        path: &'a Path,
        columns: Vec<String>,
        header_line: u64,
        time_column: &[&str],
        angle: impl FnOnce(&[String]) -> Option<AngleColumn>,
    ) -> Result<Self, RecordingError> {
        let time_index = columns
            .iter()
            .position(|c| time_column.contains(&c.as_str()))
            .ok_or_else(|| RecordingError::MissingColumn {
                path: path.to_path_buf(),
                line: header_line,
                column: time_column[0].to_string(),
            })?;
        let angle = angle(&columns);
        let angle_index = angle.as_ref().map(|a| a.index);
        let is_data = |i: &usize| *i != time_index && Some(*i) != angle_index;
        let emg_columns: Vec<usize> = (0..columns.len())
            .filter(is_data)
            .filter(|&i| columns[i].ends_with(EMG_SUFFIX))
            .collect();
        let (channels, unit) = if emg_columns.is_empty() {
            ((0..columns.len()).filter(is_data).collect(), "")
        } else {
            (emg_columns, "V")
        };
        let track = AngleTrack {
            source_label: angle_index.map_or(String::new(), |i| columns[i].clone()),
            times_s: Vec::new(),
            elbow_angle_deg: Vec::new(),
        };
        Ok(Self {
            path,
            columns,
            time_index,
            angle,
            channels,
            unit,
            times_s: Vec::new(),
            lines: Vec::new(),
            samples: Vec::new(),
            track,
        })
    }

    /// The column names, as given to [`new`](Self::new).
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Rows taken so far.
    pub fn rows(&self) -> usize {
        self.times_s.len()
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

    /// Takes one data row (`None` = an empty cell): its time, its EMG (no cell may be empty)
    /// and its angle where that cell is not empty.
    pub fn push_row(&mut self, line: u64, cells: &[Option<f64>]) -> Result<(), RecordingError> {
        let cell = |i: usize| cells.get(i).copied().flatten();
        let t = cell(self.time_index)
            .ok_or_else(|| self.cell_error(line, self.time_index, "empty time"))?;
        for &c in &self.channels {
            let value = cell(c).ok_or_else(|| self.cell_error(line, c, "empty cell"))?;
            self.samples.push(value);
        }
        if let Some(a) = &self.angle {
            if let Some(value) = cell(a.index).filter(|v| v.is_finite()) {
                if self.track.times_s.last().is_some_and(|&last| t <= last) {
                    return Err(self.cell_error(line, self.time_index, "time does not increase"));
                }
                self.track.times_s.push(t);
                self.track.elbow_angle_deg.push(value * a.to_deg);
            }
        }
        self.times_s.push(t);
        self.lines.push(line);
        Ok(())
    }

    /// Builds the recording: EMG on the uniform grid of the time column, the angle where its
    /// cell was not empty.
    pub fn into_recording(mut self) -> Result<Recording, RecordingError> {
        let sample_rate_hz = self.uniform_rate()?;
        self.samples.shrink_to_fit();
        Ok(Recording {
            source: self.path.to_path_buf(),
            emg: EmgData {
                sample_rate_hz,
                labels: self
                    .channels
                    .iter()
                    .map(|&i| self.columns[i].clone())
                    .collect(),
                units: vec![self.unit.to_string(); self.channels.len()],
                t0_s: self.times_s.first().copied().unwrap_or(0.0),
                samples: self.samples,
            },
            angle: self
                .angle
                .map(|_| self.track)
                .filter(|t| !t.times_s.is_empty()),
            warnings: Vec::new(),
        })
    }

    /// The sample rate of a uniform time column, or an error naming the first row off the grid.
    fn uniform_rate(&self) -> Result<f64, RecordingError> {
        let times_s = &self.times_s;
        let (Some(&t0), Some(&t_last)) = (times_s.first(), times_s.last()) else {
            return Err(RecordingError::NoSamples {
                path: self.path.to_path_buf(),
            });
        };
        let first_line = self.lines[0];
        if times_s.len() < 2 {
            return Err(self.cell_error(
                first_line,
                self.time_index,
                "one row only: the sample rate is unknown",
            ));
        }
        let period_s = (t_last - t0) / (times_s.len() - 1) as f64;
        let sample_rate_hz = 1.0 / period_s;
        if !(period_s > 0.0 && sample_rate_hz.is_finite()) {
            return Err(self.cell_error(first_line, self.time_index, "time does not increase"));
        }
        for (i, (&t, &line)) in times_s.iter().zip(&self.lines).enumerate() {
            let expected_s = t0 + i as f64 * period_s;
            let on_grid = (t - expected_s).abs() <= TIME_GRID_TOLERANCE_PERIODS * period_s;
            if !on_grid {
                return Err(RecordingError::NonUniformTime {
                    path: self.path.to_path_buf(),
                    line,
                    time_s: t,
                    expected_s,
                    sample_rate_hz,
                });
            }
        }
        Ok(sample_rate_hz)
    }
}

/// The reader the csv crate reads through: it notes where each line end passes, so that the
/// byte position of a record turns into its 1-based line number without the text in memory.
/// (The csv crate's own line count falls behind after CRLF line ends, as in Vicon Nexus
/// exports, and after blank lines.)
pub(crate) struct LineCounter<R> {
    inner: R,
    /// Bytes read from `inner` so far.
    read: u64,
    /// Position and byte of each `\r` and `\n` read and not yet counted: at most the csv
    /// crate's read-ahead.
    ends: VecDeque<(u64, u8)>,
    line: u64,
}

impl<R: Read> Read for LineCounter<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for (i, &b) in buf[..n].iter().enumerate() {
            if matches!(b, b'\r' | b'\n') {
                self.ends.push_back((self.read + i as u64, b));
            }
        }
        self.read += n as u64;
        Ok(n)
    }
}

impl<R> LineCounter<R> {
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            read: 0,
            ends: VecDeque::new(),
            line: 1,
        }
    }

    /// The line of the record that the csv crate says starts at `byte` (`u64::MAX`: the end of
    /// what was read). Its position points at the line end before the record (and before any
    /// skipped blank lines), so line ends are stepped over first. Positions only go forward.
    pub fn line_at(&mut self, byte: u64) -> u64 {
        let mut target = byte.min(self.read);
        while let Some(&(position, b)) = self.ends.front() {
            if position > target {
                break;
            }
            if position == target {
                target += 1; // a line end at the record's position: stepped over
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.ends.pop_front();
        }
        self.line
    }
}

/// A csv-crate error as a one-line error naming the line.
pub(crate) fn csv_error<R>(
    path: &Path,
    lines: &mut LineCounter<R>,
    e: csv::Error,
) -> RecordingError {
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
