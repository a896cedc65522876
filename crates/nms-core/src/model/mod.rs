//! The elbow model, in three layers: [`preset`] (the configuration and each preset's
//! defaults, with how each preset deviates from its source), [`validation`] (the bounds a
//! configuration must meet) and [`elbow_model`] (the running model and its outputs).

pub mod elbow_model;
pub mod preset;
pub mod validation;

pub use elbow_model::{ElbowModel, ModelOutput, MuscleOutput};
pub use preset::{ModelConfig, Preset, Tendon};
pub use validation::ModelError;
