//! Live parameters (the node's ROS 2 parameters, DESIGN.md "Parameters"),
//! derived from the parameter types themselves: every `Ranged<B>` field of a
//! method's Params is a live parameter named after the field, with the range
//! `B` (an `Initial<B>` field is read once, when the scene is built, and is not).
//! Nothing lists the parameters a second time: [`specs`] walks the serialised
//! Params, and [`with_value`] changes one field by a serde round trip, so the
//! range check is the one the scene reader uses.

use crate::ranges::ParameterBound;
use crate::Real;
use serde::de::DeserializeOwned;
use serde::ser::{self, Serialize};
use std::any::Any;
use std::fmt::Debug;

/// A parameter's value.
#[derive(Clone, Copy, Debug, PartialEq)]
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
}

impl ParameterSpec {
    pub fn double(name: impl Into<String>, v: Real, bound: ParameterBound) -> Self {
        Self { name: name.into(), value: ParameterValue::Double(v), bound }
    }
}

/// Checks `value` for the parameter `name` of `specs` without touching a
/// simulation (what the node answers a SetParameters request with).
pub fn check_parameter(specs: &[ParameterSpec], name: &str, value: ParameterValue) -> Result<(), String> {
    let spec = specs.iter().find(|s| s.name == name).ok_or_else(|| unknown(name, specs))?;
    let ParameterValue::Double(v) = value else { return Err(format!("{name} takes a double, got {value:?}")) };
    checked(spec, v)
}

/// `v` for `spec`, or why not.
pub fn checked(spec: &ParameterSpec, v: Real) -> Result<(), String> {
    if spec.bound.contains(v) {
        Ok(())
    } else {
        Err(format!("{}: {v} is out of range, allowed {}", spec.name, spec.bound.text()))
    }
}

/// The refusal of a name that is not a parameter, listing those there are.
pub fn unknown(name: &str, specs: &[ParameterSpec]) -> String {
    let known: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
    format!("unknown parameter {name}; this simulation has: {}", known.join(", "))
}

/// The live parameters of `params`, named `prefix` + field path.
pub fn specs<P: Serialize>(params: &P, prefix: &str) -> Vec<ParameterSpec> {
    let mut out = Vec::new();
    // The collector never fails: it ignores what is not a ranged number.
    let _ = params.serialize(Collector { path: prefix.to_string(), bound: None, out: &mut out });
    out
}

/// `params` with its live parameter `field` (a path below the table, `a.b`)
/// set to `v`; `Ok(None)`: no such live parameter; `Err`: refused (out of range).
pub fn with_value<P: Serialize + DeserializeOwned>(params: &P, field: &str, v: Real) -> Result<Option<P>, String> {
    let Some(spec) = specs(params, "").into_iter().find(|s| s.name == field) else { return Ok(None) };
    checked(&spec, v)?;
    let mut value = toml::Value::try_from(params).map_err(|e| format!("{field}: {e}"))?;
    let mut slot = &mut value;
    for key in field.split('.') {
        slot = slot.get_mut(key).ok_or_else(|| format!("{field}: not in the table"))?;
    }
    *slot = toml::Value::Float(crate::real_to_f64(v));
    value.try_into().map(Some).map_err(|e| format!("{field}: {e}"))
}

/// A method's parameter table with its type erased: what a material holds.
pub trait LiveParams: Any + Send + Sync + Debug {
    fn specs(&self, prefix: &str) -> Vec<ParameterSpec>;
    /// As [`with_value`].
    fn with_value(&self, field: &str, v: Real) -> Result<Option<Box<dyn LiveParams>>, String>;
    fn clone_box(&self) -> Box<dyn LiveParams>;
    fn as_any(&self) -> &dyn Any;
    /// The table as TOML (for a scene written back out).
    fn to_toml(&self) -> toml::Value;
}

impl<T: Serialize + DeserializeOwned + Clone + Debug + Send + Sync + 'static> LiveParams for T {
    fn specs(&self, prefix: &str) -> Vec<ParameterSpec> {
        specs(self, prefix)
    }

    fn with_value(&self, field: &str, v: Real) -> Result<Option<Box<dyn LiveParams>>, String> {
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
    use crate::ranges::{Initial, NonNegative, Positive, Ranged, UnitInterval};
    use serde::{Deserialize, Serialize};

    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    struct Example {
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

    #[test]
    fn a_change_goes_through_the_range_check() {
        let e = example();
        let changed = with_value(&e, "stiffness", 3.5).unwrap().unwrap();
        assert_eq!(changed.stiffness.get(), 3.5);
        assert_eq!(Example { stiffness: Ranged::new(2.0), ..changed }, e);
        let refused = with_value(&e, "share", 1.5).unwrap_err();
        assert!(refused.contains("(0, 1]"), "{refused}");
        assert!(with_value(&e, "start", 2.0).unwrap().is_none(), "an initial value is not live");
        assert!(with_value(&e, "absent", 2.0).unwrap().is_none(), "an absent option is not live");
    }
}
