//! The elbow flexion angle from marker trajectories (a C3D file's POINT data).
//!
//! Each of the three `[markers]` config entries (`shoulder`, `elbow`, `wrist`) names one marker,
//! or several joined by `+` whose midpoint is used (`EPICl+EPICm`: the elbow centre between the
//! epicondyles). A label matches a trajectory's label exactly or after a `Subject:` prefix.
//!
//! Flexion = 180° − the angle between (shoulder − elbow) and (wrist − elbow), so 0° is full
//! extension (interfaces.md `JointState.angle_rad`).
//!
//! Gap policy, per marker and before the midpoint and angle are taken: a frame where the marker
//! is invalid (`None`; the C3D reader's rule is in [`c3d`](super::c3d)) is filled by linear
//! interpolation between the nearest valid frames before and after it, however long the gap.
//! Before the first and after the last valid frame the marker is held at that frame's position.
//! Every marker with a gap yields a [`LoadWarning::MarkerGaps`] with the number of filled frames
//! and the longest gap, so a long bridged gap is visible. A marker with no valid frame at all
//! means no angle.

use super::data::{AngleTrack, LoadWarning};
use crate::config::Markers;

/// Marker positions sampled at one rate, frame-major, as a motion-capture file stores them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerTrajectories<'a> {
    pub rate_hz: f64,
    pub n_frames: usize,
    pub labels: &'a [String],
    /// `positions[frame * labels.len() + marker]`, `None` where the marker is invalid.
    pub positions: &'a [Option<[f64; 3]>],
}

/// The angle track at the markers' rate, and a warning for each marker whose gaps were filled.
/// `Err` says why no angle can be derived (a label absent, ambiguous or never valid).
pub fn from_markers(
    trajectories: &MarkerTrajectories,
    markers: &Markers,
) -> Result<(AngleTrack, Vec<LoadWarning>), String> {
    let n_frames = trajectories.n_frames;
    let mut warnings = Vec::new();
    let mut joint_centre = |role: &str, spec: &str| -> Result<Vec<[f64; 3]>, String> {
        let mut sum = vec![[0.0; 3]; n_frames];
        let parts: Vec<&str> = spec.split('+').map(str::trim).collect();
        for label in &parts {
            let index = find_marker(trajectories.labels, label)
                .map_err(|p| format!("{role} marker `{label}`: {p}"))?;
            let (filled, gaps) = filled_trajectory(trajectories, index)
                .ok_or_else(|| format!("{role} marker `{label}` has no valid frame"))?;
            if let Some(gaps) = gaps {
                warnings.push(gaps);
            }
            for (s, p) in sum.iter_mut().zip(filled) {
                for k in 0..3 {
                    s[k] += p[k] / parts.len() as f64;
                }
            }
        }
        Ok(sum)
    };
    let shoulder = joint_centre("shoulder", &markers.shoulder)?;
    let elbow = joint_centre("elbow", &markers.elbow)?;
    let wrist = joint_centre("wrist", &markers.wrist)?;
    let elbow_angle_deg = (0..n_frames)
        .map(|f| flexion_deg(shoulder[f], elbow[f], wrist[f]))
        .collect();
    let track = AngleTrack {
        source_label: format!(
            "markers {}, {}, {}",
            markers.shoulder, markers.elbow, markers.wrist
        ),
        times_s: (0..n_frames)
            .map(|f| f as f64 / trajectories.rate_hz)
            .collect(),
        elbow_angle_deg,
    };
    Ok((track, warnings))
}

/// Flexion in degrees: 180° − the inner angle at the elbow (atan2 of |u×v| and u·v, which stays
/// accurate near 0° and 180° where acos does not).
pub fn flexion_deg(shoulder: [f64; 3], elbow: [f64; 3], wrist: [f64; 3]) -> f64 {
    let u = [0, 1, 2].map(|k| shoulder[k] - elbow[k]);
    let v = [0, 1, 2].map(|k| wrist[k] - elbow[k]);
    let cross = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let cross_norm = cross.iter().map(|c| c * c).sum::<f64>().sqrt();
    let dot: f64 = (0..3).map(|k| u[k] * v[k]).sum();
    180.0 - cross_norm.atan2(dot).to_degrees()
}

/// Index of the marker called `label`, exactly or as `Subject:label`.
fn find_marker(labels: &[String], label: &str) -> Result<usize, String> {
    if let Some(i) = labels.iter().position(|l| l == label) {
        return Ok(i);
    }
    let matches: Vec<usize> = (0..labels.len())
        .filter(|&i| {
            labels[i]
                .rsplit_once(':')
                .is_some_and(|(_, name)| name == label)
        })
        .collect();
    match matches[..] {
        [i] => Ok(i),
        [] => Err("not in the file".into()),
        _ => Err(format!(
            "ambiguous: {}",
            matches
                .iter()
                .map(|&i| labels[i].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// The marker's position in every frame with gaps filled, and a warning if there were gaps;
/// `None` if it is never valid.
fn filled_trajectory(
    trajectories: &MarkerTrajectories,
    index: usize,
) -> Option<(Vec<[f64; 3]>, Option<LoadWarning>)> {
    let n_markers = trajectories.labels.len();
    let raw: Vec<Option<[f64; 3]>> = (0..trajectories.n_frames)
        .map(|f| trajectories.positions[f * n_markers + index])
        .collect();
    let valid: Vec<usize> = (0..raw.len()).filter(|&f| raw[f].is_some()).collect();
    let (&first, &last) = (valid.first()?, valid.last()?);
    let mut filled = Vec::with_capacity(raw.len());
    let mut next_valid = 0; // index into `valid` of the first valid frame >= f
    for (f, position) in raw.iter().enumerate() {
        if let Some(p) = position {
            filled.push(*p);
            next_valid += 1;
            continue;
        }
        let p = if f < first {
            raw[first].expect("valid")
        } else if f > last {
            raw[last].expect("valid")
        } else {
            let (a, b) = (valid[next_valid - 1], valid[next_valid]);
            let (pa, pb) = (raw[a].expect("valid"), raw[b].expect("valid"));
            let w = (f - a) as f64 / (b - a) as f64;
            [0, 1, 2].map(|k| pa[k] + (pb[k] - pa[k]) * w)
        };
        filled.push(p);
    }
    let missing = raw.len() - valid.len();
    let warning = (missing > 0).then(|| {
        let interior = valid.windows(2).map(|w| w[1] - w[0] - 1);
        let longest = interior
            .chain([first, raw.len() - 1 - last])
            .max()
            .unwrap_or(0);
        LoadWarning::MarkerGaps {
            label: trajectories.labels[index].clone(),
            missing_frames: missing,
            longest_gap_frames: longest,
        }
    });
    Some((filled, warning))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_arm_is_zero_and_right_angle_is_ninety() {
        let (s, e) = ([0.0, 0.0, 300.0], [0.0, 0.0, 0.0]);
        assert!(flexion_deg(s, e, [0.0, 0.0, -250.0]).abs() < 1e-12);
        assert!((flexion_deg(s, e, [250.0, 0.0, 0.0]) - 90.0).abs() < 1e-12);
        assert!((flexion_deg(s, e, [0.0, 1.0, 250.0]) - 179.77081).abs() < 1e-4);
    }

    #[test]
    fn interior_gaps_are_linear_and_end_gaps_are_held() {
        let frame = |x: f64| Some([x, 0.0, 0.0]);
        let labels = ["S:M".to_string()];
        let positions = [None, frame(1.0), None, None, frame(4.0), None];
        let trajectories = MarkerTrajectories {
            rate_hz: 100.0,
            n_frames: 6,
            labels: &labels,
            positions: &positions,
        };
        let (filled, warning) = filled_trajectory(&trajectories, 0).unwrap();
        let x: Vec<f64> = filled.iter().map(|p| p[0]).collect();
        assert_eq!(x, [1.0, 1.0, 2.0, 3.0, 4.0, 4.0]);
        assert_eq!(
            warning,
            Some(LoadWarning::MarkerGaps {
                label: "S:M".into(),
                missing_frames: 4,
                longest_gap_frames: 2
            })
        );
    }

    #[test]
    fn labels_match_after_the_subject_prefix() {
        let labels = [
            "A:EPICl".to_string(),
            "B:EPICl".to_string(),
            "A:STYLu".to_string(),
        ];
        assert_eq!(find_marker(&labels, "STYLu"), Ok(2));
        assert_eq!(find_marker(&labels, "A:EPICl"), Ok(0));
        assert!(find_marker(&labels, "EPICl")
            .unwrap_err()
            .starts_with("ambiguous"));
    }
}
