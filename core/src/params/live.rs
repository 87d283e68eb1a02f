//! Live parameters (the node's ROS 2 parameters, DESIGN.md "Parameters"),
//! derived from the parameter types themselves: every `Ranged<B>` field of a
//! method's Params is a live parameter named after the field, with the range
//! `B` (an `Initial<B>` field is read once, when the scene is built, and is not).
//! Nothing lists the parameters a second time: [`specs`] walks the serialised
//! Params, and [`with_value`] changes one field by a serde round trip, so the
//! range check is the one the scene reader uses.

use crate::params::ranges::ParameterBound;
use crate::Real;
use serde::de::DeserializeOwned;
use serde::ser::{self, Serialize};
use std::any::Any;
use std::fmt::Debug;

/// What a parameter table says of its fields: each field's doc comment,
/// as data (`#[derive(Described)]`, the crate soak-derive).
pub trait Described {
    /// (field, description) for every named field, in declaration order.
    fn field_docs() -> &'static [(&'static str, &'static str)];
}

pub use soak_derive::Described;

/// One key of a table as the docs show it.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyDoc {
    pub key: &'static str,
    /// Its default as TOML; `None` when the table has required keys and no default of its own.
    pub default: Option<String>,
    /// Its range as a live parameter; `None` when it is not one, or when the
    /// table has no defaults to read it from.
    pub live_range: Option<&'static str>,
    pub description: &'static str,
}

/// The keys of the table `P`, each with its default, its live range and its description.
pub fn key_docs<P: Serialize + DeserializeOwned + Described>() -> Vec<KeyDoc> {
    let defaults: Option<P> = toml::Value::Table(toml::Table::new()).try_into().ok();
    let default_table = defaults.as_ref().and_then(|d| toml::Value::try_from(d).ok());
    let live = defaults.as_ref().map_or_else(Vec::new, |d| specs(d, ""));
    P::field_docs()
        .iter()
        .map(|&(key, description)| KeyDoc {
            key,
            default: default_table.as_ref().and_then(|t| t.get(key)).map(|v| v.to_string()),
            live_range: live.iter().find(|s| s.name == key).map(|s| s.bound.text()),
            description,
        })
        .collect()
}

/// A parameter's value.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ParameterValue {
    Double(Real),
    Bool(bool),
}

/// A parameter, its current value and its allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSpec {
    pub name: String,
    pub value: ParameterValue,
    pub bound: ParameterBound,
    /// What it is, with its unit (the field's doc comment; empty if it has none).
    pub description: &'static str,
}

impl ParameterSpec {
    pub fn double(name: impl Into<String>, v: Real, bound: ParameterBound) -> Self {
        Self { name: name.into(), value: ParameterValue::Double(v), bound, description: "" }
    }

    pub fn described(self, description: &'static str) -> Self {
        Self { description, ..self }
    }
}

/// Why a parameter change is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParameterError {
    #[error("unknown parameter {name}; this simulation has: {}", known.join(", "))]
    Unknown { name: String, known: Vec<String> },
    #[error("{name} takes a double, got {got}")]
    WrongType { name: String, got: String },
    #[error("{name}: {value} is out of range, allowed {range}")]
    OutOfRange { name: String, value: Real, range: &'static str },
    /// The table refused the value after its range check (its own rules).
    #[error("{name}: {reason}")]
    Refused { name: String, reason: String },
}

impl ParameterError {
    /// The same refusal for the parameter named `name` (a table's field named in full).
    pub fn renamed(self, name: impl Into<String>) -> Self {
        let name = name.into();
        match self {
            Self::Unknown { known, .. } => Self::Unknown { name, known },
            Self::WrongType { got, .. } => Self::WrongType { name, got },
            Self::OutOfRange { value, range, .. } => Self::OutOfRange { name, value, range },
            Self::Refused { reason, .. } => Self::Refused { name, reason },
        }
    }
}

/// Checks `value` for the parameter `name` of `specs` without touching a
/// simulation (what the node answers a SetParameters request with).
pub fn check_parameter(specs: &[ParameterSpec], name: &str, value: ParameterValue) -> Result<(), ParameterError> {
    let spec = specs.iter().find(|s| s.name == name).ok_or_else(|| unknown(name, specs))?;
    let ParameterValue::Double(v) = value else { return Err(wrong_type(name, value)) };
    checked(spec, v)
}

/// `v` for `spec`, or why not.
pub fn checked(spec: &ParameterSpec, v: Real) -> Result<(), ParameterError> {
    match spec.bound.contains(v) {
        true => Ok(()),
        false => Err(ParameterError::OutOfRange { name: spec.name.clone(), value: v, range: spec.bound.text() }),
    }
}

/// The refusal of a name that is not a parameter, listing those there are.
pub fn unknown(name: &str, specs: &[ParameterSpec]) -> ParameterError {
    ParameterError::Unknown { name: name.to_string(), known: specs.iter().map(|s| s.name.clone()).collect() }
}

/// The refusal of a value that is not a double.
pub fn wrong_type(name: &str, value: ParameterValue) -> ParameterError {
    ParameterError::WrongType { name: name.to_string(), got: format!("{value:?}") }
}

/// The live parameters of `params`, named `prefix` + field path.
pub fn specs<P: Serialize + Described>(params: &P, prefix: &str) -> Vec<ParameterSpec> {
    let mut out = Vec::new();
    // The collector never fails: it ignores what is not a ranged number.
    let _ = params.serialize(Collector { path: prefix.to_string(), bound: None, out: &mut out });
    for spec in &mut out {
        let below = spec.name[prefix.len()..].trim_start_matches('.');
        let field = below.split('.').next().unwrap_or(below);
        spec.description = P::field_docs().iter().find(|(name, _)| *name == field).map_or("", |(_, doc)| doc);
    }
    out
}

/// `params` with its live parameter `field` (a path below the table, `a.b`)
/// set to `v`; `Ok(None)`: no such live parameter; `Err`: refused (out of range).
pub fn with_value<P: Serialize + DeserializeOwned + Described>(
    params: &P,
    field: &str,
    v: Real,
) -> Result<Option<P>, ParameterError> {
    let Some(spec) = specs(params, "").into_iter().find(|s| s.name == field) else { return Ok(None) };
    checked(&spec, v)?;
    let refused = |reason: String| ParameterError::Refused { name: field.to_string(), reason };
    let mut value = toml::Value::try_from(params).map_err(|e| refused(e.to_string()))?;
    let mut slot = &mut value;
    for key in field.split('.') {
        slot = slot.get_mut(key).ok_or_else(|| refused("not in the table".into()))?;
    }
    *slot = toml::Value::Float(crate::real_to_f64(v));
    value.try_into().map(Some).map_err(|e: toml::de::Error| refused(e.message().to_string()))
}

/// A method's parameter table with its type erased: what a material holds.
pub trait LiveParams: Any + Send + Sync + Debug {
    fn specs(&self, prefix: &str) -> Vec<ParameterSpec>;
    /// [`Described::field_docs`].
    fn field_docs(&self) -> &'static [(&'static str, &'static str)];
    /// As [`with_value`].
    fn with_value(&self, field: &str, v: Real) -> Result<Option<Box<dyn LiveParams>>, ParameterError>;
    fn clone_box(&self) -> Box<dyn LiveParams>;
    fn as_any(&self) -> &dyn Any;
    /// The table as TOML (for a scene written back out).
    fn to_toml(&self) -> toml::Value;
}

impl<T: Serialize + DeserializeOwned + Described + Clone + Debug + Send + Sync + 'static> LiveParams for T {
    fn specs(&self, prefix: &str) -> Vec<ParameterSpec> {
        specs(self, prefix)
    }

    fn field_docs(&self) -> &'static [(&'static str, &'static str)] {
        T::field_docs()
    }

    fn with_value(&self, field: &str, v: Real) -> Result<Option<Box<dyn LiveParams>>, ParameterError> {
        Ok(with_value(self, field, v)?.map(|p| Box::new(p) as Box<dyn LiveParams>))
    }

    fn clone_box(&self) -> Box<dyn LiveParams> {
        Box::new(self.clone())
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn to_toml(&self) -> toml::Value {
        toml::Value::try_from(self).unwrap_or_else(|_| toml::Value::Table(Default::default()))
    }
}

impl Clone for Box<dyn LiveParams> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Walks a serialised value and keeps every number inside a `Ranged` newtype.
struct Collector<'a> {
    path: String,
    /// Set inside a `Ranged` newtype: the number met next is a live parameter.
    bound: Option<ParameterBound>,
    out: &'a mut Vec<ParameterSpec>,
}

impl Collector<'_> {
    fn number(self, v: Real) -> Result<(), Never> {
        if let Some(bound) = self.bound {
            self.out.push(ParameterSpec::double(self.path, v, bound));
        }
        Ok(())
    }

    fn field(&mut self, key: &str) -> Collector<'_> {
        let path = if self.path.is_empty() || self.path.ends_with('.') {
            format!("{}{key}", self.path)
        } else {
            format!("{}.{key}", self.path)
        };
        Collector { path, bound: None, out: self.out }
    }
}

/// The collector's error type; it never produces one.
#[derive(Debug)]
struct Never;

impl std::fmt::Display for Never {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("unreachable")
    }
}

impl std::error::Error for Never {}

impl ser::Error for Never {
    fn custom<T: std::fmt::Display>(_: T) -> Self {
        Never
    }
}

macro_rules! ignore {
    ($($method:ident($t:ty)),* $(,)?) => {
        $(fn $method(self, _: $t) -> Result<(), Never> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for Collector<'a> {
    type Ok = ();
    type Error = Never;
    type SerializeSeq = ser::Impossible<(), Never>;
    type SerializeTuple = ser::Impossible<(), Never>;
    type SerializeTupleStruct = ser::Impossible<(), Never>;
    type SerializeTupleVariant = ser::Impossible<(), Never>;
    type SerializeMap = ser::Impossible<(), Never>;
    type SerializeStruct = Self;
    type SerializeStructVariant = ser::Impossible<(), Never>;

    ignore!(
        serialize_bool(bool),
        serialize_i8(i8),
        serialize_i16(i16),
        serialize_i32(i32),
        serialize_i64(i64),
        serialize_u8(u8),
        serialize_u16(u16),
        serialize_u32(u32),
        serialize_u64(u64),
        serialize_char(char),
        serialize_str(&str),
        serialize_bytes(&[u8]),
        serialize_unit_struct(&'static str),
    );

    #[allow(clippy::unnecessary_cast)]
    fn serialize_f32(self, v: f32) -> Result<(), Never> {
        self.number(v as Real)
    }

    #[allow(clippy::unnecessary_cast)]
    fn serialize_f64(self, v: f64) -> Result<(), Never> {
        self.number(v as Real)
    }

    fn serialize_none(self) -> Result<(), Never> {
        Ok(())
    }

    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<(), Never> {
        value.serialize(self)
    }

    fn serialize_unit(self) -> Result<(), Never> {
        Ok(())
    }

    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Never> {
        Ok(())
    }

    fn serialize_newtype_struct<T: ?Sized + Serialize>(self, name: &'static str, value: &T) -> Result<(), Never> {
        let bound = ParameterBound::named(name).or(self.bound);
        value.serialize(Collector { bound, ..self })
    }

    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), Never> {
        Ok(())
    }

    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, Never> {
        Err(Never)
    }

    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, Never> {
        Err(Never)
    }

    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self::SerializeTupleStruct, Never> {
        Err(Never)
    }

    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Never> {
        Err(Never)
    }

    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Never> {
        Err(Never)
    }

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Never> {
        Ok(self)
    }

    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Never> {
        Err(Never)
    }
}

impl ser::SerializeStruct for Collector<'_> {
    type Ok = ();
    type Error = Never;

    fn serialize_field<T: ?Sized + Serialize>(&mut self, key: &'static str, value: &T) -> Result<(), Never> {
        // A sequence or map inside is skipped, not an error for the fields after it.
        let _ = value.serialize(self.field(key));
        Ok(())
    }

    fn end(self) -> Result<(), Never> {
        Ok(())
    }
}

/// The fields of the struct `T` as serde names them (an empty list for
/// anything that is not a struct).
pub(crate) fn serde_fields<T: serde::de::DeserializeOwned>() -> &'static [&'static str] {
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(FieldNames(&mut fields)); // Always an error: it stops at the struct's name.
    fields
}

/// A deserializer that only notes the fields a struct asks for.
struct FieldNames<'a>(&'a mut &'static [&'static str]);

impl<'de> serde::Deserializer<'de> for FieldNames<'_> {
    type Error = serde::de::value::Error;

    fn deserialize_any<V: serde::de::Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
        Err(serde::de::Error::custom("not a struct"))
    }

    fn deserialize_struct<V: serde::de::Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Self::Error> {
        *self.0 = fields;
        Err(serde::de::Error::custom("fields noted"))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option unit
        unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ranges::{Initial, NonNegative, Positive, Ranged, UnitInterval};
    use serde::{Deserialize, Serialize};

    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
    struct Example {
        /// Stiffness k (N/m),
        /// on two lines.
        stiffness: Ranged<Positive>,
        share: Option<Ranged<UnitInterval>>,
        absent: Option<Ranged<NonNegative>>,
        start: Initial<Positive>,
        label: String,
    }

    fn example() -> Example {
        Example {
            stiffness: Ranged::new(2.0),
            share: Some(Ranged::new(0.5)),
            absent: None,
            start: Initial::new(1.0),
            label: "x".into(),
        }
    }

    #[test]
    fn ranged_fields_are_the_live_parameters() {
        let names: Vec<(String, ParameterBound)> =
            specs(&example(), "m.").into_iter().map(|s| (s.name, s.bound)).collect();
        assert_eq!(
            names,
            [("m.stiffness".to_string(), ParameterBound::Positive), ("m.share".into(), ParameterBound::UnitInterval)]
        );
    }

    /// The field's doc comment is the parameter's description, its lines joined.
    #[test]
    fn a_parameter_is_described_by_its_field_doc() {
        let specs = specs(&example(), "m.");
        assert_eq!(specs[0].description, "Stiffness k (N/m), on two lines.");
        assert_eq!(specs[1].description, "", "share has no doc comment");
        let keys = key_docs::<Example>();
        assert_eq!(keys.len(), 5);
        assert_eq!((keys[0].key, keys[0].description), ("stiffness", "Stiffness k (N/m), on two lines."));
        // A table with required keys has no defaults to read the ranges from.
        assert_eq!((&keys[0].default, keys[0].live_range), (&None, None));
    }

    #[test]
    fn a_change_goes_through_the_range_check() {
        let e = example();
        let changed = with_value(&e, "stiffness", 3.5).unwrap().unwrap();
        assert_eq!(changed.stiffness.get(), 3.5);
        assert_eq!(Example { stiffness: Ranged::new(2.0), ..changed }, e);
        let refused = with_value(&e, "share", 1.5).unwrap_err().to_string();
        assert!(refused.contains("(0, 1]"), "{refused}");
        assert!(with_value(&e, "start", 2.0).unwrap().is_none(), "an initial value is not live");
        assert!(with_value(&e, "absent", 2.0).unwrap().is_none(), "an absent option is not live");
    }
}
