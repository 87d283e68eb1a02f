//! A PointCloud2 read from the network with a bound on its size, checked before
//! its data is copied: a cloud of more than `MAX_POINTS` points (or more than
//! `MAX_POINTS` × 1 KiB of data) decodes as [`BoundedCloud::Oversized`] with its
//! sizes, and its bytes are looked at, never copied or allocated for. (The DDS
//! layer still holds the sample it received; this keeps the node from making
//! a second copy, and from allocating anything for a cloud it will refuse.)

use crate::sensor_msgs::{PointCloud2, PointField};
use crate::std_msgs::Header;
use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::fmt;

/// Bytes a point may take in a bounded cloud.
const MAX_POINT_BYTES: usize = 1024;

/// A cloud as it arrived: within the bound, or only its sizes.
#[derive(Clone, Debug, PartialEq)]
pub enum BoundedCloud<const MAX_POINTS: usize> {
    Kept(PointCloud2),
    Oversized { points: u64, data_bytes: usize },
}

impl<'de, const MAX_POINTS: usize> Deserialize<'de> for BoundedCloud<MAX_POINTS> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        const FIELDS: &[&str] =
            &["header", "height", "width", "fields", "is_bigendian", "point_step", "row_step", "data", "is_dense"];
        deserializer.deserialize_struct("PointCloud2", FIELDS, CloudVisitor::<MAX_POINTS>)
    }
}

struct CloudVisitor<const MAX_POINTS: usize>;

impl<'de, const MAX_POINTS: usize> Visitor<'de> for CloudVisitor<MAX_POINTS> {
    type Value = BoundedCloud<MAX_POINTS>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a sensor_msgs/PointCloud2")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let missing = |what: &str| de::Error::custom(format!("PointCloud2 ends before its {what}"));
        let header: Header = seq.next_element()?.ok_or_else(|| missing("header"))?;
        let height: u32 = seq.next_element()?.ok_or_else(|| missing("height"))?;
        let width: u32 = seq.next_element()?.ok_or_else(|| missing("width"))?;
        let fields: Vec<PointField> = seq.next_element()?.ok_or_else(|| missing("fields"))?;
        let is_bigendian: bool = seq.next_element()?.ok_or_else(|| missing("is_bigendian"))?;
        let point_step: u32 = seq.next_element()?.ok_or_else(|| missing("point_step"))?;
        let row_step: u32 = seq.next_element()?.ok_or_else(|| missing("row_step"))?;
        let points = u64::from(height) * u64::from(width);
        let max_bytes = if points > MAX_POINTS as u64 { 0 } else { MAX_POINTS.saturating_mul(MAX_POINT_BYTES) };
        let data = seq.next_element_seed(BoundedBytes { max_bytes })?.ok_or_else(|| missing("data"))?;
        let is_dense: bool = seq.next_element()?.ok_or_else(|| missing("is_dense"))?;
        Ok(match data {
            Bytes::Kept(data) if points <= MAX_POINTS as u64 => BoundedCloud::Kept(PointCloud2 {
                header,
                height,
                width,
                fields,
                is_bigendian,
                point_step,
                row_step,
                data,
                is_dense,
            }),
            Bytes::Kept(data) => BoundedCloud::Oversized { points, data_bytes: data.len() },
            Bytes::Skipped(data_bytes) => BoundedCloud::Oversized { points, data_bytes },
        })
    }
}

enum Bytes {
    Kept(Vec<u8>),
    /// Over the bound: only the length.
    Skipped(usize),
}

/// A `uint8[]` kept only up to `max_bytes` (a longer one is skipped, not copied).
struct BoundedBytes {
    max_bytes: usize,
}

impl<'de> DeserializeSeed<'de> for BoundedBytes {
    type Value = Bytes;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Bytes, D::Error> {
        deserializer.deserialize_bytes(self)
    }
}

impl<'de> Visitor<'de> for BoundedBytes {
    type Value = Bytes;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a uint8[]")
    }

    fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Bytes, E> {
        Ok(if v.len() <= self.max_bytes { Bytes::Kept(v.to_vec()) } else { Bytes::Skipped(v.len()) })
    }

    fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<Bytes, E> {
        Ok(if v.len() <= self.max_bytes { Bytes::Kept(v) } else { Bytes::Skipped(v.len()) })
    }

    /// Deserializers that present `uint8[]` as a sequence: elements past the
    /// bound are read and counted, not stored.
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Bytes, A::Error> {
        let mut kept = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(self.max_bytes).min(1 << 20));
        let mut count = 0usize;
        while let Some(b) = seq.next_element::<u8>()? {
            if count < self.max_bytes {
                kept.push(b);
            }
            count += 1;
        }
        Ok(if count <= self.max_bytes { Bytes::Kept(kept) } else { Bytes::Skipped(count) })
    }
}
