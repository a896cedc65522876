//! The real-time sEMG-to-elbow-torque service: configuration, command line and commands.
//!
//! An exoskeleton controller does not depend on this crate: the message contract, [`messages`],
//! is the crate `elbow-msgs`, re-exported here. It depends on iceoryx2 alone (which it
//! re-exports at the node's exact version), and its documentation shows a controller's
//! subscriber loop; `examples/rust-controller` is a complete one.
//!
//! The node's own side: [`ipc`] (services and ports) and [`rt`] (the 1 kHz loop into which a
//! [`rt::TickHandler`] plugs).

pub mod bench;
pub mod calibrate;
/// Child processes killed and reaped on drop: public for the integration tests only.
pub mod child;
pub mod cli;
pub mod commands;
pub mod config;
pub mod control;
pub mod ipc;
pub use elbow_msgs as messages;
pub mod pipeline;
pub mod recording;
pub mod report;
pub mod rt;
pub mod shutdown;
pub mod simulation;
pub mod source;
pub mod synth;
pub mod table;
