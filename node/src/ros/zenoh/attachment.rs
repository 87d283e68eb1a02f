//! The attachment rmw_zenoh puts on every sample (`attachment_helpers.cpp`):
//! sequence number and source timestamp (int64, nanoseconds since the Unix
//! epoch), then the publisher's 16-byte GID, in zenoh-ext's serialisation
//! (little-endian integers; an array as its length, then its bytes).

use zenoh::bytes::ZBytes;
use zenoh_ext::{ZDeserializer, ZSerializer};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Attachment {
    pub sequence_number: i64,
    pub source_timestamp: i64,
    pub source_gid: [u8; 16],
}

impl Attachment {
    pub fn to_bytes(&self) -> ZBytes {
        let mut serializer = ZSerializer::new();
        serializer.serialize(self.sequence_number);
        serializer.serialize(self.source_timestamp);
        serializer.serialize(self.source_gid);
        serializer.finish()
    }

    pub fn from_bytes(bytes: &ZBytes) -> Option<Self> {
        let mut deserializer = ZDeserializer::new(bytes);
        let attachment = Self {
            sequence_number: deserializer.deserialize().ok()?,
            source_timestamp: deserializer.deserialize().ok()?,
            source_gid: deserializer.deserialize().ok()?,
        };
        deserializer.done().then_some(attachment)
    }
}

/// Nanoseconds since the Unix epoch, as rmw's source timestamps.
pub fn now_ns() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_rmw_zenohs() {
        let gid = std::array::from_fn(|i| i as u8 + 1);
        let a = Attachment { sequence_number: 3, source_timestamp: 0x0102_0304_0506_0708, source_gid: gid };
        let bytes = a.to_bytes().to_bytes().into_owned();
        let mut expected = vec![3, 0, 0, 0, 0, 0, 0, 0, 8, 7, 6, 5, 4, 3, 2, 1, 16];
        expected.extend(1..=16u8);
        assert_eq!(bytes, expected);
        assert_eq!(Attachment::from_bytes(&a.to_bytes()), Some(a));
        assert_eq!(Attachment::from_bytes(&ZBytes::from(vec![1u8, 2, 3])), None);
    }
}
