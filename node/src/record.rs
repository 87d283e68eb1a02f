//! MCAP recording (DESIGN.md "Recordings"): rosbag2-compatible — profile `ros2`,
//! schemas `ros2msg` with their full text, messages `cdr` — chunked and zstd
//! compressed on a writer thread of its own, so compression overlaps the
//! simulation (a bounded queue: a recording never drops a message; when the
//! disk falls behind, the simulation waits). The scene goes in as an attachment `scene.toml` and a metadata
//! record `soak`, so a recording says how it was made. Every complete chunk is
//! on disk, so a killed run stays readable up to its last chunk; `finish` (also
//! run on Ctrl-C and SIGTERM) writes the summary.

use crate::cdr;
use anyhow::{Context, Result};
use serde::Serialize;
use soak_msgs::schema::{self, MessageSchema};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;

pub const PARTICLES_TOPIC: &str = "/soak/particles";
pub const STATS_TOPIC: &str = "/soak/stats";
pub const WETNESS_TOPIC: &str = "/soak/wetness";
pub const CLOCK_TOPIC: &str = "/clock";
/// Inputs are recorded at the simulation time of the step boundary they were applied at.
pub const CONTROL_TOPIC: &str = "/soak/control_particles";
/// Accepted parameter changes (rcl_interfaces/ParameterEvent), at the boundary they were applied at.
pub const PARAMETERS_TOPIC: &str = "/soak/parameter_updates";

/// Chunk size: small enough that a crash loses little, large enough to compress well.
/// zstd level 1: measured at 100k particles, level 3 costs 40 ms per frame, level 1 24 ms.
const CHUNK_BYTES: u64 = 4 << 20;

/// Messages waiting for the writer thread.
const QUEUE: usize = 8;

/// A running recording: messages go to the writer thread.
pub struct Recorder {
    path: PathBuf,
    sender: Option<SyncSender<Entry>>,
    thread: Option<JoinHandle<Result<()>>>,
    messages: u64,
}

struct Entry {
    topic: &'static str,
    time_ns: u64,
    payload: Vec<u8>,
}

impl Recorder {
    /// Creates `path`, writes the scene into it and starts the writer thread.
    pub fn create(
        path: &Path,
        scene_name: &str,
        scene_file: &str,
        scene_text: &str,
        command_line: &str,
    ) -> Result<Self> {
        let mut file = McapFile::create(path, scene_name, scene_file, scene_text, command_line)?;
        let (sender, receiver) = sync_channel::<Entry>(QUEUE);
        let thread = std::thread::Builder::new()
            .name("soak-recorder".into())
            .spawn(move || -> Result<()> {
                for entry in receiver {
                    file.write(entry)?;
                }
                file.finish()
            })
            .context("starting the recording thread")?;
        Ok(Self { path: path.to_path_buf(), sender: Some(sender), thread: Some(thread), messages: 0 })
    }

    /// Records `message` on `topic` at `time_ns` (simulation time).
    pub fn write<T: Serialize>(&mut self, topic: &'static str, time_ns: u64, message: &T) -> Result<()> {
        self.write_encoded(topic, time_ns, cdr::encode(message)?)
    }

    /// Records an already CDR-encoded message.
    pub fn write_encoded(&mut self, topic: &'static str, time_ns: u64, payload: Vec<u8>) -> Result<()> {
        let sender = self.sender.as_ref().context("the recording is closed")?;
        if sender.send(Entry { topic, time_ns, payload }).is_err() {
            // The writer stopped: its error says why.
            return Err(self.join().err().unwrap_or_else(|| anyhow::anyhow!("the recording thread stopped")));
        }
        self.messages += 1;
        Ok(())
    }

    pub fn messages(&self) -> u64 {
        self.messages
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes what is queued, the last chunk and the summary.
    pub fn finish(mut self) -> Result<PathBuf> {
        self.join()?;
        Ok(self.path.clone())
    }

    fn join(&mut self) -> Result<()> {
        self.sender = None;
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| anyhow::anyhow!("the recording thread panicked"))?,
            None => Ok(()),
        }
        .with_context(|| format!("recording {}", self.path.display()))
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// The MCAP file itself (owned by the writer thread).
struct McapFile {
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<&'static str, (u16, u32)>,
}

impl McapFile {
    fn create(path: &Path, scene_name: &str, scene_file: &str, scene_text: &str, command_line: &str) -> Result<Self> {
        let file = File::create(path).with_context(|| format!("creating recording {}", path.display()))?;
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .compression_level(1)
            .create(BufWriter::new(file))
            .with_context(|| format!("starting recording {}", path.display()))?;
        writer.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: "scene.toml".into(),
            media_type: "application/toml".into(),
            data: std::borrow::Cow::Borrowed(scene_text.as_bytes()),
        })?;
        let metadata = BTreeMap::from([
            ("scene_name".to_string(), scene_name.to_string()),
            ("scene_file".to_string(), scene_file.to_string()),
            ("scene_toml".to_string(), scene_text.to_string()),
            ("command_line".to_string(), command_line.to_string()),
            ("soak_version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ]);
        writer.write_metadata(&mcap::records::Metadata { name: "soak".into(), metadata })?;
        let mut recorder = Self { writer, channels: BTreeMap::new() };
        recorder.add_channel(PARTICLES_TOPIC, &schema::POINT_CLOUD2)?;
        recorder.add_channel(WETNESS_TOPIC, &schema::POINT_CLOUD2)?;
        recorder.add_channel(STATS_TOPIC, &schema::DIAGNOSTIC_ARRAY)?;
        recorder.add_channel(CLOCK_TOPIC, &schema::CLOCK)?;
        recorder.add_channel(CONTROL_TOPIC, &schema::POINT_CLOUD2)?;
        recorder.add_channel(PARAMETERS_TOPIC, &schema::PARAMETER_EVENT)?;
        Ok(recorder)
    }

    fn add_channel(&mut self, topic: &'static str, schema: &MessageSchema) -> Result<()> {
        let schema_id = self.writer.add_schema(schema.name, "ros2msg", schema.full_text().as_bytes())?;
        let channel = self.writer.add_channel(schema_id, topic, "cdr", &BTreeMap::new())?;
        self.channels.insert(topic, (channel, 0));
        Ok(())
    }

    fn write(&mut self, entry: Entry) -> Result<()> {
        let (channel_id, sequence) =
            self.channels.get_mut(entry.topic).with_context(|| format!("no channel {}", entry.topic))?;
        *sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: *channel_id,
            sequence: *sequence,
            log_time: entry.time_ns,
            publish_time: entry.time_ns,
        };
        self.writer.write_to_known_channel(&header, &entry.payload)?;
        Ok(())
    }

    fn finish(mut self) -> Result<()> {
        self.writer.finish()?;
        Ok(())
    }
}
