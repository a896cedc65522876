//! What the controller saw, for its closing line: samples, VALID ones, and the continuity of
//! `seq`, which the node increments by one per tick, so that a gap is a lost sample.

use std::fmt;

use elbow_msgs::TorqueSample;

#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    pub received: u64,
    pub valid: u64,
    /// Places where `seq` jumped forward by more than one.
    pub gaps: u64,
    /// Samples missing in those gaps.
    pub lost: u64,
    /// Places where `seq` went back: the node restarted and counts from 0 again.
    pub restarts: u64,
    first_seq: Option<u64>,
    last_seq: Option<u64>,
}

impl Summary {
    pub fn record(&mut self, sample: &TorqueSample) {
        self.received += 1;
        self.valid += u64::from(sample.is_valid());
        match self.last_seq {
            None => self.first_seq = Some(sample.seq),
            Some(last) if sample.seq <= last => self.restarts += 1,
            Some(last) if sample.seq > last + 1 => {
                self.gaps += 1;
                self.lost += sample.seq - last - 1;
            }
            Some(_) => {}
        }
        self.last_seq = Some(sample.seq);
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} samples", self.received)?;
        if let (Some(first), Some(last)) = (self.first_seq, self.last_seq) {
            write!(f, " (seq {first}..{last})")?;
        }
        write!(
            f,
            ", {} VALID, {} seq gaps ({} samples lost), {} node restarts; MSG_VERSION {}",
            self.valid,
            self.gaps,
            self.lost,
            self.restarts,
            elbow_msgs::MSG_VERSION
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use elbow_msgs::status;

    fn summary_of(seqs: &[u64]) -> Summary {
        let mut summary = Summary::default();
        for &seq in seqs {
            summary.record(&TorqueSample {
                seq,
                status: if seq % 2 == 0 {
                    status::VALID
                } else {
                    status::WARMUP
                },
                ..TorqueSample::default()
            });
        }
        summary
    }

    #[test]
    fn contiguous_seq_has_no_gap() {
        let summary = summary_of(&[5, 6, 7, 8]);
        assert_eq!((summary.received, summary.valid), (4, 2));
        assert_eq!((summary.gaps, summary.lost, summary.restarts), (0, 0, 0));
        assert!(summary
            .to_string()
            .starts_with("4 samples (seq 5..8), 2 VALID, 0 seq gaps"));
    }

    #[test]
    fn counts_lost_samples_and_restarts_apart() {
        let summary = summary_of(&[0, 1, 4, 5, 9, 0, 1]);
        assert_eq!((summary.gaps, summary.lost, summary.restarts), (2, 5, 1));
    }
}
