//! `uint8[]` fields: serialised as a sequence (length, then bytes), which is what
//! CDR needs — `serde_bytes` would make CDR serializers such as `cdr-encoding`
//! write the bytes without their length. Deserialised through `serde_bytes`, which
//! accepts both forms.

use serde::ser::SerializeSeq;
use serde::{Deserializer, Serializer};

pub fn serialize<S: Serializer>(bytes: &[u8], serializer: S) -> Result<S::Ok, S::Error> {
    let mut seq = serializer.serialize_seq(Some(bytes.len()))?;
    for b in bytes {
        seq.serialize_element(b)?;
    }
    seq.end()
}

pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<u8>, D::Error> {
    serde_bytes::deserialize(deserializer)
}
