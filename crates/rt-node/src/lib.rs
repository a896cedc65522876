//! The real-time sEMG-to-elbow-torque service: configuration, command line and commands.
//!
//! An exoskeleton controller needs only [`messages`] and iceoryx2 `=0.10.0`: it subscribes to
//! `elbow/torque` and gets one [`messages::TorqueSample`] per millisecond, and it can sleep on
//! the same-named event service, which the node notifies after every sample.
//!
//! ```no_run
//! use iceoryx2::prelude::*;
//! use rt_node::messages::TorqueSample;
//!
//! # fn main() -> Result<(), Box<dyn core::error::Error>> {
//! let node = NodeBuilder::new().create::<ipc::Service>()?;
//! let name: ServiceName = "elbow/torque".try_into()?;
//! let torque = node.service_builder(&name).publish_subscribe::<TorqueSample>().open()?;
//! let subscriber = torque.subscriber_builder().create()?;
//! let wake_up = node.service_builder(&name).event().open_or_create()?.listener_builder().create()?;
//!
//! loop {
//!     wake_up.timed_wait(|_| {}, core::time::Duration::from_millis(5))?;
//!     while let Some(sample) = subscriber.receive()? {
//!         // fail-safe: torque_nm is 0.0 whenever VALID is clear
//!         let command_nm = if sample.is_valid() { sample.torque_nm } else { 0.0 };
//!         println!("seq {} -> {command_nm:+.3} N·m", sample.seq);
//!     }
//! }
//! # }
//! ```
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
pub mod messages;
pub mod pipeline;
pub mod recording;
pub mod report;
pub mod rt;
pub mod shutdown;
pub mod simulation;
pub mod source;
pub mod synth;
pub mod table;
