//! MCAP recording (DESIGN.md "Recordings"): rosbag2-compatible — profile `ros2`,
//! schemas `ros2msg` with their full text, messages `cdr` — chunked and zstd
//! compressed on a writer thread of its own, so compression overlaps the
//! simulation (a bounded queue: a recording never drops a message; when the
//! disk falls behind, the simulation waits). The scene goes in as an attachment
//! `scene.toml` and a metadata record `soak`, so a recording says how it was made.
//!
//! The file on disk only ever ends between records: the writer builds each chunk
//! in memory (mcap's non-seeking mode, so no length field is patched later) and
//! [`CommitSink`] hands the finished records to the file in one `write` after
//! each call. A killed run (even `kill -9`) leaves a file that reads to its last
//! chunk, and chunks close after [`CHUNK_WALL_TIME`] as well as at
//! [`CHUNK_BYTES`], so a crash loses at most about a second of wall time; a
//! write that fails (disk full, RLIMIT_FSIZE) is cut back to the last
//! whole record and stops the recording with the reason. `finish` (also run on
//! Ctrl-C and SIGTERM) writes the summary.

use crate::cdr;
use anyhow::{Context, Result};
use serde::Serialize;
use soak_msgs::schema::{self, MessageSchema};
use soak_msgs::sensor_msgs::PointCloud2;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

pub const PARTICLES_TOPIC: &str = crate::topics::PARTICLES.name;
pub const STATS_TOPIC: &str = crate::topics::STATS.name;
pub const WETNESS_TOPIC: &str = crate::topics::WETNESS.name;
pub const CLOCK_TOPIC: &str = crate::topics::CLOCK.name;
/// Inputs are recorded at the simulation time of the step boundary they were applied at.
pub const CONTROL_TOPIC: &str = crate::topics::CONTROL.name;
/// Accepted parameter changes (rcl_interfaces/ParameterEvent), at the boundary they were applied at.
pub const PARAMETERS_TOPIC: &str = crate::topics::PARAMETER_UPDATES.name;
/// The surface meshes (`--record-surface`), at the time of the frame they were made from.
pub const SURFACE_TOPIC: &str = crate::topics::SURFACE.name;

/// The channels every output frame records one message on, in the order
/// [`Recorder::write_frame`] writes them.
/// The clock comes first, so a player has set the time before the frame's messages.
pub const FRAME_CHANNELS: [(&str, &MessageSchema); 4] = [
    (CLOCK_TOPIC, &schema::CLOCK),
    (PARTICLES_TOPIC, &schema::POINT_CLOUD2),
    (WETNESS_TOPIC, &schema::POINT_CLOUD2),
    (STATS_TOPIC, &schema::DIAGNOSTIC_ARRAY),
];
/// The channels of the inputs applied at step boundaries.
const INPUT_CHANNELS: [(&str, &MessageSchema); 2] =
    [(CONTROL_TOPIC, &schema::POINT_CLOUD2), (PARAMETERS_TOPIC, &schema::PARAMETER_EVENT)];
/// Channels made at their first message: `/soak/surface` with `--record-surface`.
const OPTIONAL_CHANNELS: [(&str, &MessageSchema); 1] = [(SURFACE_TOPIC, &schema::MARKER_ARRAY)];
/// Messages one output frame records.
pub const FRAME_MESSAGES: u64 = FRAME_CHANNELS.len() as u64;

/// Chunk size: small enough that a crash loses little, large enough to compress well.
/// zstd level 1: measured at 100k particles, level 3 costs 40 ms per frame, level 1 24 ms.
const CHUNK_BYTES: u64 = 4 << 20;
/// A chunk is also closed when it has been open this long, so that a crash
/// (even `kill -9`) loses at most about this much wall time of a slow run:
/// with size alone a run writing a small frame a second lost its first
/// minutes.
const CHUNK_WALL_TIME: std::time::Duration = std::time::Duration::from_secs(1);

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
    payload: Payload,
}

/// A message as it reaches the writer thread.
enum Payload {
    Encoded(Vec<u8>),
    /// A cloud shared with the other consumers of its frame: encoded on the writer thread.
    Cloud(Arc<PointCloud2>),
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
                use std::sync::mpsc::RecvTimeoutError;
                loop {
                    match receiver.recv_timeout(CHUNK_WALL_TIME) {
                        Ok(entry) => file.write(entry)?,
                        // Nothing new for a while: what is in the open chunk goes to disk.
                        Err(RecvTimeoutError::Timeout) => file.close_chunk_if_old()?,
                        Err(RecvTimeoutError::Disconnected) => break,
                    }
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
        self.send(Entry { topic, time_ns, payload: Payload::Encoded(payload) })
    }

    /// Records a cloud shared with other consumers; the writer thread encodes it.
    pub fn write_cloud(&mut self, topic: &'static str, time_ns: u64, cloud: Arc<PointCloud2>) -> Result<()> {
        self.send(Entry { topic, time_ns, payload: Payload::Cloud(cloud) })
    }

    fn send(&mut self, entry: Entry) -> Result<()> {
        let sender = self.sender.as_ref().context("the recording is closed")?;
        if sender.send(entry).is_err() {
            // The writer stopped: its error says why.
            return Err(self.join().err().unwrap_or_else(|| anyhow::anyhow!("the recording thread stopped")));
        }
        self.messages += 1;
        Ok(())
    }

    /// One output frame: a message on each of [`FRAME_CHANNELS`], in its order, at the clock's time.
    pub fn write_frame(&mut self, frame: &crate::frame::Frame) -> Result<()> {
        let time_ns = frame.clock.clock.as_nanos();
        for (topic, _) in FRAME_CHANNELS {
            match topic {
                CLOCK_TOPIC => self.write(topic, time_ns, &frame.clock)?,
                PARTICLES_TOPIC => self.write_cloud(topic, time_ns, frame.particles.clone())?,
                WETNESS_TOPIC => self.write_cloud(topic, time_ns, frame.wetness.clone())?,
                STATS_TOPIC => self.write(topic, time_ns, &frame.stats)?,
                other => unreachable!("frame channel {other} has no message in Frame"),
            }
        }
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
    /// A recorder dropped without [`Recorder::finish`] (a run that failed)
    /// still stops its writer; what the writer failed on is said, not lost.
    fn drop(&mut self) {
        if let Err(e) = self.join() {
            eprintln!("soak: {e:#}");
        }
    }
}

/// Where the MCAP writer's bytes go: into memory, and to the file only when
/// [`CommitSink::commit`] is called between writer calls, when they end at a
/// record boundary.
///
/// Between commits the file always ends in a Footer (summary_start 0: "no
/// summary, read linearly") and the end magic, so readers that look for the
/// footer first, like Python's `mcap`, read a killed run too. A commit keeps the
/// file valid at every instant: it writes the next provisional footer past the
/// new end (the tail is a footer again at once), then the new records except
/// their first 37 bytes (behind the old footer, which readers stop at), then
/// those 37 bytes over the old footer in one small write. The last commit (the
/// writer's own summary and footer) goes the same way, except that its footer
/// is its own. A failed write is cut back to the last valid file.
#[derive(Clone)]
struct CommitSink {
    shared: Arc<Mutex<SinkState>>,
}

struct SinkState {
    file: File,
    pending: Vec<u8>,
    /// Where the provisional footer starts: every byte before it is in a whole record.
    end: u64,
}

/// A Footer record (opcode 0x02, length 20, summary_start 0, summary_offset_start 0,
/// summary_crc 0) and the end magic: 37 bytes.
const PROVISIONAL_FOOTER: [u8; 37] = {
    let mut b = [0u8; 37];
    b[0] = 0x02;
    b[1] = 20;
    let magic = super::MAGIC;
    let mut k = 0;
    while k < 8 {
        b[29 + k] = magic[k];
        k += 1;
    }
    b
};

impl CommitSink {
    fn new(file: File) -> Self {
        Self { shared: Arc::new(Mutex::new(SinkState { file, pending: Vec::new(), end: 0 })) }
    }

    fn state(&self) -> std::io::Result<std::sync::MutexGuard<'_, SinkState>> {
        self.shared.lock().map_err(|_| std::io::Error::other("the recording sink is poisoned"))
    }

    /// Puts the pending records on disk. `last`: they end with the writer's own
    /// footer and magic (after `finish`), so no provisional footer follows.
    /// Fewer than 37 pending bytes wait for the next commit (they could not
    /// cover the old footer in one piece).
    fn commit(&self, last: bool) -> std::io::Result<()> {
        use std::os::unix::fs::FileExt;
        let mut state = self.state()?;
        let n = PROVISIONAL_FOOTER.len();
        if state.pending.len() < n && !last {
            return Ok(());
        }
        let SinkState { file, pending, end } = &mut *state;
        let at = *end;
        let new_end = at + pending.len() as u64;
        let written = (|| {
            if at == 0 {
                // A new file: nothing to keep valid yet.
                file.write_all_at(pending, 0)?;
                return file.write_all_at(&PROVISIONAL_FOOTER, new_end);
            }
            // The file's tail stays a footer throughout: first the next one past
            // the new end, then the records behind the old footer, then over it.
            if !last {
                file.write_all_at(&PROVISIONAL_FOOTER, new_end)?;
            }
            file.write_all_at(&pending[n..], at + n as u64)?;
            file.write_all_at(&pending[..n], at)?;
            if last {
                file.set_len(new_end)?;
            }
            Ok(())
        })();
        match written {
            Ok(()) => {
                *end = new_end;
                pending.clear();
                Ok(())
            }
            Err(e) => {
                // Back to the last valid file: its records, then a provisional footer.
                pending.clear();
                if let Err(cut) = file.set_len(at).and_then(|()| file.write_all_at(&PROVISIONAL_FOOTER, at)) {
                    eprintln!("soak: cutting the recording back to its last whole record failed too: {cut}");
                }
                Err(e)
            }
        }
    }

    /// Bytes on disk in whole records.
    fn committed(&self) -> u64 {
        self.state().map(|s| s.end).unwrap_or(0)
    }
}

impl Write for CommitSink {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.state()?.pending.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The MCAP file itself (owned by the writer thread).
struct McapFile {
    writer: mcap::Writer<mcap::write::NoSeek<CommitSink>>,
    sink: CommitSink,
    path: PathBuf,
    channels: BTreeMap<&'static str, (u16, u32)>,
    /// When the open chunk took its first message (`None`: no open chunk).
    chunk_opened: Option<std::time::Instant>,
}

impl McapFile {
    fn create(path: &Path, scene_name: &str, scene_file: &str, scene_text: &str, command_line: &str) -> Result<Self> {
        let file = File::create(path).with_context(|| format!("creating recording {}", path.display()))?;
        let sink = CommitSink::new(file);
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .compression_level(1)
            .disable_seeking(true)
            .create(mcap::write::NoSeek::new(sink.clone()))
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
        let mut recorder =
            Self { writer, sink, path: path.to_path_buf(), channels: BTreeMap::new(), chunk_opened: None };
        for (topic, message_schema) in FRAME_CHANNELS.into_iter().chain(INPUT_CHANNELS) {
            recorder.add_channel(topic, message_schema)?;
        }
        recorder.commit(false)?;
        Ok(recorder)
    }

    /// Puts what the writer finished on disk.
    fn commit(&self, last: bool) -> Result<()> {
        self.sink.commit(last).map_err(|e| {
            anyhow::anyhow!(
                "writing {} failed ({e}); the recording stops here and reads to its last whole chunk ({} bytes)",
                self.path.display(),
                self.sink.committed()
            )
        })
    }

    fn add_channel(&mut self, topic: &'static str, schema: &MessageSchema) -> Result<()> {
        let schema_id = self.writer.add_schema(schema.name, "ros2msg", schema.full_text().as_bytes())?;
        let channel = self.writer.add_channel(schema_id, topic, "cdr", &BTreeMap::new())?;
        self.channels.insert(topic, (channel, 0));
        Ok(())
    }

    fn write(&mut self, entry: Entry) -> Result<()> {
        if !self.channels.contains_key(entry.topic) {
            if let Some((topic, schema)) = OPTIONAL_CHANNELS.into_iter().find(|(t, _)| *t == entry.topic) {
                self.add_channel(topic, schema)?;
            }
        }
        let (channel_id, sequence) =
            self.channels.get_mut(entry.topic).with_context(|| format!("no channel {}", entry.topic))?;
        *sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: *channel_id,
            sequence: *sequence,
            log_time: entry.time_ns,
            publish_time: entry.time_ns,
        };
        let bytes = match entry.payload {
            Payload::Encoded(bytes) => bytes,
            Payload::Cloud(cloud) => cdr::encode_point_cloud(&cloud),
        };
        self.writer.write_to_known_channel(&header, &bytes)?;
        self.chunk_opened.get_or_insert_with(std::time::Instant::now);
        self.close_chunk_if_old()?;
        self.commit(false)
    }

    /// Closes the open chunk (and puts it on disk) once it is [`CHUNK_WALL_TIME`] old.
    /// The writer's own closes by size are not seen here: the clock runs from the
    /// first message after the last timed close, so at high data rates a timed
    /// close may cut a chunk short, which costs some compression and no data.
    fn close_chunk_if_old(&mut self) -> Result<()> {
        if self.chunk_opened.is_some_and(|t| t.elapsed() >= CHUNK_WALL_TIME) {
            self.writer.flush()?;
            self.chunk_opened = None;
            self.commit(false)?;
        }
        Ok(())
    }

    fn finish(mut self) -> Result<()> {
        self.writer.finish()?;
        self.commit(true)
    }
}
