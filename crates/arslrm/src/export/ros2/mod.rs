//! ROS 2 messages as rosbag2 records them in MCAP: plain CDR payloads
//! ([`cdr`]), the message types with their `ros2msg` schema texts
//! ([`msgs`], [`schema`]), and the MCAP file around them ([`mcap_out`]).
//!
//! Self-contained: this layer knows nothing of plans or frames; the exporter
//! fills the message structs (in ENU/NED already) and hands them to
//! [`McapOut`].
//!
//! ```
//! use arslrm::export::ros2::{msgs::TrajectorySetpoint, McapOut};
//! let mut out = McapOut::new()?;
//! let ch = out.add_channel::<TrajectorySetpoint>("/fmu/in/trajectory_setpoint")?;
//! out.write(&ch, 1_000_000, &TrajectorySetpoint { timestamp: 1_000, ..Default::default() })?;
//! let bytes: Vec<u8> = out.finish()?;
//! assert_eq!(&bytes[..8], b"\x89MCAP0\r\n");
//! # Ok::<(), arslrm::export::ros2::Ros2Error>(())
//! ```

pub mod cdr;
pub mod mcap_out;
pub mod msgs;
pub mod schema;
#[cfg(test)]
mod tests;

pub use cdr::{CdrWriter, Encode};
pub use mcap_out::{Channel, McapOut};
pub use msgs::RosMessage;

/// What can go wrong encoding a message or writing the MCAP file.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// A string, sequence or byte blob longer than CDR's `u32` length field.
    #[error("{what} has {len} elements, more than a CDR length (u32) holds")]
    TooLong {
        /// Which kind of value.
        what: &'static str,
        /// Its length.
        len: usize,
    },
    /// A time that `builtin_interfaces` (int32 seconds) cannot hold, or not finite.
    #[error("time {secs} s is outside builtin_interfaces' int32 seconds")]
    TimeOutOfRange {
        /// The time, in seconds.
        secs: f64,
    },
    /// A type with no definition in [`schema`] (a bug in this module).
    #[error("no message definition for {0}")]
    UnknownType(String),
    /// The same topic registered twice.
    #[error("topic {0} is already registered")]
    DuplicateTopic(String),
    /// A channel handle from another [`McapOut`].
    #[error("channel {0} is not registered with this writer")]
    UnknownChannel(String),
    /// A message whose log time is not after the previous one on its topic.
    #[error("{topic}: message time {time_ns} ns is not after the previous one's {prev_ns} ns")]
    TimeNotIncreasing {
        /// The topic.
        topic: String,
        /// The previous message's time.
        prev_ns: u64,
        /// This message's time.
        time_ns: u64,
    },
    /// The `mcap` crate's writer failed.
    #[error("MCAP writer: {0}")]
    Mcap(#[from] mcap::McapError),
}
