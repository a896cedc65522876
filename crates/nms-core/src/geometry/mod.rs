//! Muscle paths: muscle–tendon length l_mt(θ) and moment arm r(θ) about the elbow for each
//! preset. Moment arms are signed as in OpenSim (`computeMomentArm` about `r_elbow_flex`):
//! positive for flexors, negative for extensors, so that torque = Σ r·F with flexion positive.

pub mod arm26;
pub mod double;
mod muscle_path;
pub mod paper;

pub use arm26::{Arm26Geometry, GeometryError};
pub use double::{DoubleGeometry, DoubleGeometryParams};
pub use muscle_path::MusclePath;
pub use paper::{FlexorLine, PaperGeometry, PaperGeometryParams};
