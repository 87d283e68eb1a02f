//! `uint8[]` fields in CDR: a `uint32` length, then the bytes. Written as a
//! 2-tuple (length, raw bytes) so that CDR serializers such as `cdr-encoding`
//! (used by RustDDS) copy the bytes in one go — `serde_bytes` alone would make
//! them drop the length, and a plain sequence costs a call per byte. Read back
//! through `serde_bytes`, which accepts the sequence a CDR reader presents.
//! Meant for CDR; other serde formats see a (length, bytes) pair.

use serde::ser::SerializeTuple;
use serde::{Deserializer, Serializer};

pub fn serialize<S: Serializer>(bytes: &[u8], serializer: S) -> Result<S::Ok, S::Error> {
    let length =
        u32::try_from(bytes.len()).map_err(|_| serde::ser::Error::custom("uint8[] longer than 2³² − 1 bytes"))?;
    let mut tuple = serializer.serialize_tuple(2)?;
    tuple.serialize_element(&length)?;
    tuple.serialize_element(serde_bytes::Bytes::new(bytes))?;
    tuple.end()
}

pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<u8>, D::Error> {
    serde_bytes::deserialize(deserializer)
}
