//! An MCAP file in memory, laid out as rosbag2 would for ROS 2 tools
//! (Foxglove, `ros2 bag`, the `mcap` CLI): profile `ros2`, schemas in
//! `ros2msg`, messages in `cdr`.
//!
//! Written with the `mcap` crate without its zstd/lz4 features: chunked
//! (1 MiB chunks with message indexes, so readers can seek) but the chunks
//! uncompressed (compression `""`). Deterministic: nothing of the clock or
//! the machine goes in; the header's library is this crate's name and
//! version rather than the `mcap` crate's, so an `mcap` update does not
//! change the bytes by itself.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::marker::PhantomData;

use super::cdr::CdrWriter;
use super::msgs::RosMessage;
use super::Ros2Error;

/// The MCAP header's profile for ROS 2 files.
pub const PROFILE: &str = "ros2";
/// The header's library field.
pub const LIBRARY: &str = concat!("arslrm/", env!("CARGO_PKG_VERSION"));

/// A registered topic carrying messages of type `M`: from [`McapOut::add_channel`],
/// valid with that writer only.
#[derive(Debug)]
pub struct Channel<M> {
    index: usize,
    topic: String,
    _type: PhantomData<fn(&M)>,
}

impl<M> Channel<M> {
    /// The topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }
}

/// Per-topic state.
#[derive(Debug)]
struct ChannelState {
    topic: String,
    type_name: &'static str,
    id: u16,
    sequence: u32,
    last_ns: Option<u64>,
}

/// An MCAP file being written into memory.
pub struct McapOut {
    writer: mcap::Writer<Cursor<Vec<u8>>>,
    cdr: CdrWriter,
    channels: Vec<ChannelState>,
}

impl std::fmt::Debug for McapOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapOut")
            .field("channels", &self.channels)
            .finish_non_exhaustive()
    }
}

impl McapOut {
    /// An empty file: magic and header (profile `ros2`) written.
    pub fn new() -> Result<Self, Ros2Error> {
        let options = mcap::WriteOptions::new()
            .compression(None)
            .profile(PROFILE)
            .library(LIBRARY);
        let writer = options.create(Cursor::new(Vec::new()))?;
        Ok(Self {
            writer,
            cdr: CdrWriter::new(),
            channels: Vec::new(),
        })
    }

    /// Registers `topic` for messages of type `M`: its schema (once per
    /// type; name `pkg/msg/Type`, encoding `ros2msg`) and a channel
    /// (encoding `cdr`, no metadata).
    pub fn add_channel<M: RosMessage>(&mut self, topic: &str) -> Result<Channel<M>, Ros2Error> {
        if self.channels.iter().any(|c| c.topic == topic) {
            return Err(Ros2Error::DuplicateTopic(topic.to_string()));
        }
        let text = M::schema_text()?;
        // `add_schema` returns the existing id for identical content.
        let schema_id = self
            .writer
            .add_schema(M::TYPE_NAME, "ros2msg", text.as_bytes())?;
        let id = self
            .writer
            .add_channel(schema_id, topic, "cdr", &BTreeMap::new())?;
        self.channels.push(ChannelState {
            topic: topic.to_string(),
            type_name: M::TYPE_NAME,
            id,
            sequence: 0,
            last_ns: None,
        });
        Ok(Channel {
            index: self.channels.len() - 1,
            topic: topic.to_string(),
            _type: PhantomData,
        })
    }

    /// Writes `msg` on `channel` at `time_ns` (log time = publish time), with
    /// the channel's next sequence number (from 1). Times must increase
    /// strictly per channel.
    pub fn write<M: RosMessage>(
        &mut self,
        channel: &Channel<M>,
        time_ns: u64,
        msg: &M,
    ) -> Result<(), Ros2Error> {
        let state = self
            .channels
            .get_mut(channel.index)
            .filter(|s| s.topic == channel.topic && s.type_name == M::TYPE_NAME)
            .ok_or_else(|| Ros2Error::UnknownChannel(channel.topic.clone()))?;
        if let Some(prev_ns) = state.last_ns.filter(|&prev| time_ns <= prev) {
            return Err(Ros2Error::TimeNotIncreasing {
                topic: state.topic.clone(),
                prev_ns,
                time_ns,
            });
        }
        self.cdr.reset();
        msg.encode(&mut self.cdr)?;
        let header = mcap::records::MessageHeader {
            channel_id: state.id,
            sequence: state.sequence.wrapping_add(1),
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, self.cdr.as_bytes())?;
        state.sequence = header.sequence;
        state.last_ns = Some(time_ns);
        Ok(())
    }

    /// Closes the file (last chunk, summary, footer) and returns its bytes.
    pub fn finish(mut self) -> Result<Vec<u8>, Ros2Error> {
        self.writer.finish()?;
        Ok(self.writer.into_inner().into_inner())
    }
}
