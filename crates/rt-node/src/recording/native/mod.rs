//! The project's own recording format, written by `rt-node record` and read by `replay`:
//! the container and its types in `format`, where records fall in time in `timeline`,
//! [`NativeFile`] reads it, [`NativeWriter`] writes it frame by frame, and [`NativeRecorder`]
//! writes it from live messages, checking each against the reader's rules first.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `EMGELBOW` |
//! | 2 | format version ([`FORMAT_VERSION`]) |
//! | 4 | header length H |
//! | 4 | CRC-32 of the H header bytes |
//! | H | [`NativeHeader`], postcard: `MSG_VERSION`, sample rate, channel labels and units, muscle order |
//! | … | frames: length L (4 bytes), CRC-32 of those 4 length bytes (4), CRC-32 of the payload (4), L payload bytes: one [`NativeRecord`], postcard |
//!
//! The header carries the message-layout version and the muscle order, so a reader can refuse a
//! file whose records it would misread (the iceoryx2 record-and-replay header does the same).
//!
//! Reading: a file that ends inside a frame (the recorder was killed) reads up to the last whole
//! frame and says so in [`NativeFile::truncation`] and in
//! [`LoadWarning::Truncated`](super::LoadWarning::Truncated); a frame whose length or payload
//! fails its CRC, whose length exceeds [`MAX_FRAME_BYTES`] or whose payload does not decode is an
//! error naming the frame index and byte offset. The length has a CRC of its own so that a
//! damaged length pointing past the end of the file is not mistaken for a cut file. A gap
//! between EMG blocks is filled with NaN so later samples keep their time, up to a bound on all
//! gaps together (2^24 values); a file past it is refused, naming the frame and the gap.
//!
//! Compatibility: a file is read only by a build with the same [`FORMAT_VERSION`] and a
//! [`MSG_VERSION`] whose layouts are the file's (from `OLDEST_SAME_LAYOUT_VERSION` on); there
//! is no promise beyond.

mod format;
mod reader;
mod recorder;
mod timeline;
mod writer;

/// The message layouts' version (interfaces.md), which the records mirror.
pub use crate::messages::MSG_VERSION;
pub use format::{
    EmgBlock, JointRecord, NativeHeader, NativeRecord, EXTENSION, FORMAT_VERSION, MAGIC,
    MAX_FRAME_BYTES,
};
pub use reader::{NativeFile, Truncation};
pub use recorder::{NativeRecorder, MAX_PENDING_RECORDS};
pub use writer::NativeWriter;
