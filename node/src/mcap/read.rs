//! Reading MCAP files from outside, safely. Two faults of the `mcap` crate
//! (0.24 and 0.25), found by `soak fuzz mcap`: its `MessageStream` and
//! `ChunkFlattener` set no record length limit inside chunks, so a damaged
//! length makes them allocate exabytes and abort the process; and its streaming
//! chunk decompression loops forever when a zstd frame ends before the chunk's
//! stated size. So the record structure is walked here (opcode, u64 length,
//! body, every length checked against the bytes there are), each chunk is
//! decompressed by zstd itself up to its stated size (never past
//! [`MAX_RECORD_BYTES`]) and checked against that size and its CRC, and the
//! `mcap` crate only parses single record bodies. A file cut inside a chunk
//! (a copy that stopped) yields the whole records of that chunk's readable
//! part, then the error; end magic is not required; the first error ends the stream.

use mcap::records::Record;
use mcap::McapError;
use std::collections::{HashMap, VecDeque};
use std::io::Read;

/// Larger than any message soak writes: a frame cloud takes 67 bytes a point,
/// so this holds 8 M particles.
pub const MAX_RECORD_BYTES: usize = 512 << 20;

use super::MAGIC;
const OP_CHUNK: u8 = 0x06;

/// Every record of `bytes`, chunks unpacked, in file order; an `Err` ends it.
pub struct Records<'a> {
    rest: &'a [u8],
    started: bool,
    /// Records of the chunk being read, and the error that ends it, if it was cut.
    unpacked: VecDeque<Record<'static>>,
    pending_error: Option<McapError>,
    done: bool,
}

impl<'a> Records<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { rest: bytes, started: false, unpacked: VecDeque::new(), pending_error: None, done: false }
    }

    /// The next record of the file itself (a chunk is unpacked into `unpacked`).
    fn next_outer(&mut self) -> mcap::McapResult<Option<Record<'static>>> {
        if !self.started {
            self.started = true;
            self.rest = self.rest.strip_prefix(MAGIC).ok_or(McapError::BadMagic)?;
        }
        if self.rest.is_empty() || self.rest.starts_with(MAGIC) {
            self.done = true;
            return Ok(None);
        }
        let (opcode, length) = match self.rest {
            [opcode, length @ ..] if length.len() >= 8 => {
                (*opcode, u64::from_le_bytes(length[..8].try_into().map_err(|_| McapError::UnexpectedEof)?))
            }
            _ => return Err(McapError::UnexpectedEof),
        };
        let available = self.rest.len() - 9;
        let whole = usize::try_from(length).ok().filter(|&n| n <= available);
        match whole {
            Some(n) => {
                let body = &self.rest[9..9 + n];
                self.rest = &self.rest[9 + n..];
                if opcode == OP_CHUNK {
                    self.unpacked = unpack(body, true)?;
                    Ok(None)
                } else {
                    Ok(Some(mcap::parse_record(opcode, body)?.into_owned()))
                }
            }
            None if opcode == OP_CHUNK => {
                // Cut inside a chunk: its readable records, then the error.
                self.unpacked = unpack(&self.rest[9..], false).unwrap_or_default();
                self.pending_error = Some(McapError::UnexpectedEof);
                self.done = true;
                Ok(None)
            }
            None => Err(McapError::UnexpectedEof),
        }
    }
}

/// The records of a chunk body; `whole`: the body is complete, so its size and CRC must match.
fn unpack(body: &[u8], whole: bool) -> mcap::McapResult<VecDeque<Record<'static>>> {
    let mut at = body;
    let mut take = |n: usize| -> mcap::McapResult<&[u8]> {
        let (head, tail) = at.split_at_checked(n).ok_or(McapError::UnexpectedEoc)?;
        at = tail;
        Ok(head)
    };
    let u64_at = |b: &[u8]| u64::from_le_bytes(b.try_into().unwrap_or_default());
    let _times = take(16)?;
    let uncompressed_size = u64_at(take(8)?);
    let uncompressed_crc = u32::from_le_bytes(take(4)?.try_into().unwrap_or_default());
    let name_length = u32::from_le_bytes(take(4)?.try_into().unwrap_or_default()) as usize;
    let compression = std::str::from_utf8(take(name_length)?).map_err(|_| McapError::UnexpectedEoc)?.to_string();
    let records_length = u64_at(take(8)?);
    let compressed =
        if whole { take(usize::try_from(records_length).map_err(|_| McapError::UnexpectedEoc)?)? } else { at };
    let size = usize::try_from(uncompressed_size)
        .ok()
        .filter(|&n| n <= MAX_RECORD_BYTES)
        .ok_or(McapError::ChunkTooLarge(uncompressed_size))?;
    let content: Vec<u8> = match compression.as_str() {
        "" => compressed[..compressed.len().min(size)].to_vec(),
        "zstd" => {
            let mut out = Vec::new();
            let read =
                zstd::stream::read::Decoder::new(compressed).and_then(|d| d.take(size as u64).read_to_end(&mut out));
            // A cut chunk ends inside its zstd frame: keep what was decoded.
            if let (Err(e), true) = (read, whole) {
                return Err(McapError::DecompressionError(e.to_string()));
            }
            out
        }
        other => return Err(McapError::UnsupportedCompression(other.to_string())),
    };
    if whole {
        if content.len() != size {
            return Err(McapError::UnexpectedEoc);
        }
        let calculated = crc32fast::hash(&content);
        if uncompressed_crc != 0 && calculated != uncompressed_crc {
            return Err(McapError::BadChunkCrc { saved: uncompressed_crc, calculated });
        }
    }
    let mut records = VecDeque::new();
    let mut rest = &content[..];
    while let [opcode, after @ ..] = rest {
        let Some(length) = after.get(..8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default())) else { break };
        let Some(body) = usize::try_from(length).ok().and_then(|n| after.get(8..8 + n)) else {
            if whole {
                return Err(McapError::UnexpectedEoc);
            }
            break;
        };
        records.push_back(mcap::parse_record(*opcode, body)?.into_owned());
        rest = &after[8 + body.len()..];
    }
    Ok(records)
}

impl Iterator for Records<'_> {
    type Item = mcap::McapResult<Record<'static>>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(record) = self.unpacked.pop_front() {
                return Some(Ok(record));
            }
            if let Some(e) = self.pending_error.take() {
                return Some(Err(e));
            }
            if self.done {
                return None;
            }
            match self.next_outer() {
                Ok(Some(record)) => return Some(Ok(record)),
                Ok(None) => {}
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
    }
}

/// A message with its channel's topic.
pub struct Message {
    pub topic: String,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// Every message of `bytes` in file order; an `Err` (the first damage) ends it.
pub fn messages(bytes: &[u8]) -> impl Iterator<Item = mcap::McapResult<Message>> + '_ {
    let mut topics: HashMap<u16, String> = HashMap::new();
    Records::new(bytes).filter_map(move |record| match record {
        Ok(Record::Channel(c)) => {
            topics.insert(c.id, c.topic);
            None
        }
        Ok(Record::Message { header, data }) => Some(match topics.get(&header.channel_id) {
            Some(topic) => Ok(Message { topic: topic.clone(), log_time: header.log_time, data: data.into_owned() }),
            None => Err(mcap::McapError::UnknownChannel(header.sequence, header.channel_id)),
        }),
        Ok(_) => None,
        Err(e) => Some(Err(e)),
    })
}
