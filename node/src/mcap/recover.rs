//! `soak recover FILE`: rewrite a damaged recording (cut short by a crash, a
//! full disk or a copy that stopped) as a complete MCAP file with a summary,
//! like `mcap recover`. Every record up to the first damaged one is kept:
//! schemas, channels, messages (chunks are read, and a damaged chunk's whole
//! messages before the damage), attachments and metadata, in file order.

use anyhow::{anyhow, Context, Result};
use mcap::records::Record;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

/// What a recovery kept, and where it stopped.
#[derive(Debug, Clone, Default)]
pub struct RecoveryReport {
    pub messages: u64,
    pub channels: usize,
    pub attachments: usize,
    pub metadata: usize,
    pub input_bytes: u64,
    /// Why reading stopped before the end, if it did.
    pub damage: Option<String>,
    /// Whether the input was closed properly (it has a DataEnd and a summary).
    pub finished: bool,
}

pub fn recover(input: &Path, output: &Path) -> Result<RecoveryReport> {
    if input == output {
        return Err(anyhow!("recover writes a new file: choose an output other than {}", input.display()));
    }
    let bytes = std::fs::read(input).with_context(|| format!("reading {}", input.display()))?;
    let file = std::fs::File::create(output).with_context(|| format!("creating {}", output.display()))?;
    recover_into(&bytes, BufWriter::new(file)).with_context(|| format!("writing {}", output.display()))
}

/// Reads the MCAP `bytes` as far as they are whole and writes them complete to `out`.
pub fn recover_into<W: std::io::Write + std::io::Seek>(bytes: &[u8], out: W) -> Result<RecoveryReport> {
    let writer = mcap::WriteOptions::new()
        .profile(recorded_profile(bytes).unwrap_or_default())
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .create(out)?;
    let mut copy =
        Copier { writer, schemas: BTreeMap::new(), channels: BTreeMap::new(), report: RecoveryReport::default() };
    copy.report.input_bytes = bytes.len() as u64;
    copy.copy_records(bytes)?;
    copy.writer.finish()?;
    Ok(copy.report)
}

/// The profile of the file's Header record (`ros2` for soak's own recordings).
fn recorded_profile(bytes: &[u8]) -> Option<String> {
    match super::read::Records::new(bytes).next()? {
        Ok(Record::Header(h)) => Some(h.profile),
        _ => None,
    }
}

struct Copier<W: std::io::Write + std::io::Seek> {
    writer: mcap::Writer<W>,
    /// Input schema id → output schema id.
    schemas: BTreeMap<u16, u16>,
    /// Input channel id → output channel id.
    channels: BTreeMap<u16, u16>,
    report: RecoveryReport,
}

impl<W: std::io::Write + std::io::Seek> Copier<W> {
    /// Copies records in file order, chunks unpacked as they decompress (the
    /// whole messages of a cut chunk are kept), until the summary or the damage.
    fn copy_records(&mut self, bytes: &[u8]) -> Result<()> {
        if !bytes.starts_with(super::MAGIC) {
            return Err(anyhow!("not an MCAP file: it does not start with the MCAP magic bytes"));
        }
        for record in super::read::Records::new(bytes) {
            match record {
                // The summary after DataEnd repeats schemas and channels: the writer builds its own.
                Ok(Record::DataEnd(_)) => {
                    self.report.finished = true;
                    break;
                }
                Ok(Record::Footer(_)) => break,
                Ok(other) => self.copy(other)?,
                Err(e) => {
                    self.report.damage = Some(format!("after {} messages: {e}", self.report.messages));
                    break;
                }
            }
        }
        Ok(())
    }

    fn copy(&mut self, record: Record) -> Result<()> {
        match record {
            Record::Schema { header, data } => {
                let id = self.writer.add_schema(&header.name, &header.encoding, &data)?;
                self.schemas.insert(header.id, id);
            }
            Record::Channel(c) => {
                let schema = match c.schema_id {
                    0 => 0,
                    s => {
                        *self.schemas.get(&s).ok_or_else(|| anyhow!("channel {} names unknown schema {s}", c.topic))?
                    }
                };
                let id = self.writer.add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)?;
                self.channels.insert(c.id, id);
                self.report.channels += 1;
            }
            Record::Message { header, data } => {
                let channel = *self
                    .channels
                    .get(&header.channel_id)
                    .ok_or_else(|| anyhow!("a message names unknown channel {}", header.channel_id))?;
                let header = mcap::records::MessageHeader { channel_id: channel, ..header };
                self.writer.write_to_known_channel(&header, &data)?;
                self.report.messages += 1;
            }
            Record::Attachment { header, data, .. } => {
                self.writer.attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })?;
                self.report.attachments += 1;
            }
            Record::Metadata(m) => {
                self.writer.write_metadata(&m)?;
                self.report.metadata += 1;
            }
            // Indexes, statistics and the old summary are rebuilt by the writer.
            _ => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small recording: header, schema, channel, a few messages, metadata; complete.
    fn recording(path: &Path) -> Vec<u8> {
        let file = std::fs::File::create(path).unwrap();
        let mut w =
            mcap::WriteOptions::new().profile("ros2").chunk_size(Some(200)).create(BufWriter::new(file)).unwrap();
        let schema = w.add_schema("std_msgs/msg/String", "ros2msg", b"string data").unwrap();
        let channel = w.add_channel(schema, "/chatter", "cdr", &BTreeMap::new()).unwrap();
        for k in 0..50u32 {
            let header =
                mcap::records::MessageHeader { channel_id: channel, sequence: k, log_time: k as u64, publish_time: 0 };
            w.write_to_known_channel(&header, &[0, 1, 0, 0, 4, 0, 0, 0, b'a', b'b', b'c', 0, k as u8]).unwrap();
        }
        w.write_metadata(&mcap::records::Metadata { name: "soak".into(), metadata: BTreeMap::new() }).unwrap();
        w.finish().unwrap();
        drop(w);
        std::fs::read(path).unwrap()
    }

    #[test]
    fn a_cut_file_is_rewritten_whole_up_to_the_cut() {
        let dir = std::env::temp_dir().join(format!("soak-recover-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let full = recording(&dir.join("full.mcap"));
        let whole = recover(&dir.join("full.mcap"), &dir.join("whole.mcap")).unwrap();
        assert_eq!((whole.messages, whole.channels, whole.metadata), (50, 1, 1));
        assert!(whole.damage.is_none(), "{:?}", whole.damage);
        let mut previous = 0;
        for cut in [full.len() / 5, full.len() / 2, full.len() - 40, full.len() - 1] {
            std::fs::write(dir.join("cut.mcap"), &full[..cut]).unwrap();
            let report = recover(&dir.join("cut.mcap"), &dir.join("out.mcap")).unwrap();
            assert!(report.messages >= previous && report.messages <= 50, "{cut}: {report:?}");
            previous = report.messages;
            // The output is a complete file: the summary-reading path works.
            let out = std::fs::read(dir.join("out.mcap")).unwrap();
            let summary = mcap::Summary::read(&out).unwrap().expect("a summary");
            assert_eq!(summary.stats.unwrap().message_count, report.messages);
            assert_eq!(mcap::MessageStream::new(&out).unwrap().count() as u64, report.messages);
        }
        assert!(previous >= 40, "the last cut keeps nearly everything: {previous}");
        assert!(recover(&dir.join("cut.mcap"), &dir.join("cut.mcap")).is_err(), "never overwrites its input");
        std::fs::write(dir.join("junk.mcap"), b"not an mcap").unwrap();
        let refused = recover(&dir.join("junk.mcap"), &dir.join("out.mcap")).unwrap_err();
        assert!(format!("{refused:#}").contains("magic"), "{refused:#}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
