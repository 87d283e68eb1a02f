//! `uint8[]` fields in CDR: a `uint32` length, then the bytes, copied in one go.
//! Written with `serialize_bytes`, which CDR serializers (cdr-encoding ≥ 0.11,
//! the one RustDDS uses) write as exactly that; read back through `serde_bytes`.
//! (cdr-encoding 0.10 wrote no length for `serialize_bytes`; this crate used to
//! add one by hand, which 0.11 then doubled: `data` went out with two lengths
//! and every field after it misread. The test in soak-node's `cdr` module
//! checks the encoding byte for byte against the hand-written one.)

use serde::{Deserializer, Serializer};

pub fn serialize<S: Serializer>(bytes: &[u8], serializer: S) -> Result<S::Ok, S::Error> {
    if u32::try_from(bytes.len()).is_err() {
        return Err(serde::ser::Error::custom("uint8[] longer than 2³² − 1 bytes"));
    }
    serializer.serialize_bytes(bytes)
}

pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<u8>, D::Error> {
    serde_bytes::deserialize(deserializer)
}
