//! RIHS01 type hashes (ROS 2 REP 2011, "type description distribution"), as
//! rmw_zenoh puts them in its key expressions
//! (`<domain>/<topic>/<type>/RIHS01_<hex>`): the SHA-256 of a type's
//! description — its fields with their type ids, capacities and nested type
//! names, and every type it refers to, sorted by name — written as JSON with
//! Python's default separators. Comments, constants and default values do
//! not enter it. Computed here from the `.msg` texts this crate already
//! carries for MCAP ([`crate::schema`]), so a type outside any table gets its
//! true hash (ros2-client 0.12's zenoh feature gives such types all zeros).

use crate::schema::MessageSchema;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Why a schema's text could not be hashed.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TypeHashError {
    #[error("{message}: line \"{line}\" is not `TYPE NAME`")]
    Line { message: String, line: String },
    #[error("{message}: field type {nested} is not defined in the schema")]
    Undefined { message: String, nested: String },
    #[error("{message}: array size in \"{ty}\" is not a whole number")]
    Capacity { message: String, ty: String },
}

/// type_description_interfaces/msg/FieldType ids of the primitive types.
const PRIMITIVES: &[(&str, u32)] = &[
    ("int8", 2),
    ("uint8", 3),
    ("int16", 4),
    ("uint16", 5),
    ("int32", 6),
    ("uint32", 7),
    ("int64", 8),
    ("uint64", 9),
    ("float32", 10),
    ("float64", 11),
    ("char", 13),
    ("bool", 15),
    ("byte", 16),
    ("string", 17),
];
const NESTED: u32 = 1;
const BOUNDED_STRING: u32 = 21;
/// Added to an element type's id for a fixed array, a bounded and an unbounded sequence.
const ARRAY: u32 = 48;
const BOUNDED_SEQUENCE: u32 = 96;
const UNBOUNDED_SEQUENCE: u32 = 144;

/// One field as it enters the description.
struct Field {
    name: String,
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    nested: String,
}

/// `RIHS01_<64 hex digits>` of the schema's message type.
pub fn rihs01(schema: &MessageSchema) -> Result<String, TypeHashError> {
    let texts: BTreeMap<String, &str> = std::iter::once((full_name(schema.name), schema.text))
        .chain(schema.dependencies.iter().map(|(name, text)| (full_name(name), *text)))
        .collect();
    let root = full_name(schema.name);
    let mut described: BTreeMap<String, Vec<Field>> = BTreeMap::new();
    let mut pending = vec![root.clone()];
    while let Some(name) = pending.pop() {
        if described.contains_key(&name) {
            continue;
        }
        let text =
            texts.get(&name).ok_or_else(|| TypeHashError::Undefined { message: root.clone(), nested: name.clone() })?;
        let fields = fields(&name, text)?;
        pending.extend(fields.iter().filter(|f| !f.nested.is_empty()).map(|f| f.nested.clone()));
        described.insert(name, fields);
    }
    let mut json = String::from("{\"type_description\": ");
    write_type(&mut json, &root, &described[&root]);
    json.push_str(", \"referenced_type_descriptions\": [");
    for (k, (name, fields)) in described.iter().filter(|(n, _)| **n != root).enumerate() {
        if k > 0 {
            json.push_str(", ");
        }
        write_type(&mut json, name, fields);
    }
    json.push_str("]}");
    let digest = Sha256::digest(json.as_bytes());
    Ok(digest.iter().fold(String::from("RIHS01_"), |mut out, b| {
        let _ = write!(out, "{b:02x}");
        out
    }))
}

/// `pkg/Type` or `pkg/msg/Type` as `pkg/msg/Type`.
fn full_name(name: &str) -> String {
    match name.split('/').collect::<Vec<_>>().as_slice() {
        [package, ty] => format!("{package}/msg/{ty}"),
        _ => name.to_string(),
    }
}

/// The fields of message `name` (`pkg/msg/Type`) from its `.msg` text.
fn fields(name: &str, text: &str) -> Result<Vec<Field>, TypeHashError> {
    let package = name.split('/').next().unwrap_or_default();
    let mut out = Vec::new();
    for raw in text.lines() {
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let tokens: Vec<&str> = line.split_whitespace().collect();
        let (Some(ty), Some(field)) = (tokens.first(), tokens.get(1)) else {
            return Err(TypeHashError::Line { message: name.to_string(), line: line.to_string() });
        };
        // A constant: `TYPE NAME=VALUE` or `TYPE NAME = VALUE`. A third token otherwise is a default value.
        if field.contains('=') || tokens.get(2).is_some_and(|t| t.starts_with('=')) {
            continue;
        }
        out.push(field_of(name, package, ty, field)?);
    }
    if out.is_empty() {
        // An empty message has one placeholder member (rosidl's convention).
        out.push(Field {
            name: "structure_needs_at_least_one_member".into(),
            type_id: 3,
            capacity: 0,
            string_capacity: 0,
            nested: String::new(),
        });
    }
    Ok(out)
}

fn field_of(message: &str, package: &str, ty: &str, name: &str) -> Result<Field, TypeHashError> {
    let capacity_error = || TypeHashError::Capacity { message: message.to_string(), ty: ty.to_string() };
    let parse = |n: &str| n.parse::<u64>().map_err(|_| capacity_error());
    let (element, increment, capacity) = match ty.split_once('[') {
        None => (ty, 0, 0),
        Some((element, rest)) => {
            let size = rest.strip_suffix(']').ok_or_else(capacity_error)?;
            match size.strip_prefix("<=") {
                _ if size.is_empty() => (element, UNBOUNDED_SEQUENCE, 0),
                Some(bound) => (element, BOUNDED_SEQUENCE, parse(bound)?),
                None => (element, ARRAY, parse(size)?),
            }
        }
    };
    let (base, string_capacity) = match element.split_once("<=") {
        Some(("string", bound)) => (BOUNDED_STRING, parse(bound)?),
        _ => (PRIMITIVES.iter().find(|(p, _)| *p == element).map_or(NESTED, |(_, id)| *id), 0),
    };
    let nested = if base == NESTED {
        if element.contains('/') {
            full_name(element)
        } else {
            format!("{package}/msg/{element}")
        }
    } else {
        String::new()
    };
    Ok(Field { name: name.to_string(), type_id: base + increment, capacity, string_capacity, nested })
}

fn write_type(json: &mut String, name: &str, fields: &[Field]) {
    let _ = write!(json, "{{\"type_name\": \"{name}\", \"fields\": [");
    for (k, f) in fields.iter().enumerate() {
        let _ = write!(
            json,
            "{}{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": \"{}\"}}}}",
            if k > 0 { ", " } else { "" },
            f.name,
            f.type_id,
            f.capacity,
            f.string_capacity,
            f.nested
        );
    }
    json.push_str("]}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema;

    /// The hashes rosbags 0.10 (an independent implementation of REP 2011)
    /// gives for ROS 2 Jazzy's definitions of these types.
    #[test]
    fn the_hashes_are_those_of_ros_2() {
        for (schema, expected) in [
            (&schema::POINT_CLOUD2, "RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5"),
            (&schema::DIAGNOSTIC_ARRAY, "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e"),
            (&schema::CLOCK, "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564"),
            (&schema::PARAMETER_EVENT, "RIHS01_043e627780fcad87a22d225bc2a037361dba713fca6a6b9f4b869a5aa0393204"),
            (&schema::MARKER_ARRAY, "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf"),
        ] {
            assert_eq!(rihs01(schema).unwrap(), expected, "{}", schema.name);
        }
        assert!(schema::ALL.iter().all(|s| rihs01(s).is_ok()), "every schema soak speaks hashes");
    }

    #[test]
    fn array_forms_and_bounded_strings_take_their_ids() {
        let f = field_of("p/msg/T", "p", "int32[4]", "a").unwrap();
        assert_eq!((f.type_id, f.capacity), (6 + ARRAY, 4));
        let f = field_of("p/msg/T", "p", "float64[<=3]", "b").unwrap();
        assert_eq!((f.type_id, f.capacity), (11 + BOUNDED_SEQUENCE, 3));
        let f = field_of("p/msg/T", "p", "string<=10", "c").unwrap();
        assert_eq!((f.type_id, f.string_capacity), (BOUNDED_STRING, 10));
        let f = field_of("p/msg/T", "p", "Other[]", "d").unwrap();
        assert_eq!((f.type_id, f.nested.as_str()), (NESTED + UNBOUNDED_SEQUENCE, "p/msg/Other"));
        assert!(field_of("p/msg/T", "p", "int32[x]", "e").is_err());
    }

    #[test]
    fn a_type_the_schema_does_not_define_is_an_error() {
        let broken = MessageSchema { name: "p/msg/T", text: "q/Missing m\n", dependencies: &[] };
        assert!(matches!(rihs01(&broken), Err(TypeHashError::Undefined { .. })));
    }
}
