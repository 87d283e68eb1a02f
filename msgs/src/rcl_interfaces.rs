//! rcl_interfaces: parameter events.

use crate::builtin_interfaces::Time;
use serde::{Deserialize, Serialize};

/// rcl_interfaces/msg/ParameterValue (`type` is one of the `ParameterType` codes).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterValue {
    #[serde(rename = "type")]
    pub kind: u8,
    pub bool_value: bool,
    pub integer_value: i64,
    pub double_value: f64,
    pub string_value: String,
    #[serde(with = "crate::seq_bytes")]
    pub byte_array_value: Vec<u8>,
    pub bool_array_value: Vec<bool>,
    pub integer_array_value: Vec<i64>,
    pub double_array_value: Vec<f64>,
    pub string_array_value: Vec<String>,
}

/// rcl_interfaces/msg/ParameterType codes.
pub mod parameter_type {
    pub const NOT_SET: u8 = 0;
    pub const BOOL: u8 = 1;
    pub const INTEGER: u8 = 2;
    pub const DOUBLE: u8 = 3;
    pub const STRING: u8 = 4;
    pub const BYTE_ARRAY: u8 = 5;
    pub const BOOL_ARRAY: u8 = 6;
    pub const INTEGER_ARRAY: u8 = 7;
    pub const DOUBLE_ARRAY: u8 = 8;
    pub const STRING_ARRAY: u8 = 9;
}

impl ParameterValue {
    pub fn double(v: f64) -> Self {
        Self { kind: parameter_type::DOUBLE, double_value: v, ..Default::default() }
    }

    pub fn boolean(v: bool) -> Self {
        Self { kind: parameter_type::BOOL, bool_value: v, ..Default::default() }
    }

    pub fn integer(v: i64) -> Self {
        Self { kind: parameter_type::INTEGER, integer_value: v, ..Default::default() }
    }
}

/// rcl_interfaces/msg/Parameter
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    pub name: String,
    pub value: ParameterValue,
}

/// rcl_interfaces/msg/ParameterEvent
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterEvent {
    pub stamp: Time,
    pub node: String,
    pub new_parameters: Vec<Parameter>,
    pub changed_parameters: Vec<Parameter>,
    pub deleted_parameters: Vec<Parameter>,
}

pub const PARAMETER_VALUE_MSG: &str = "uint8 type\nbool bool_value\nint64 integer_value\nfloat64 double_value\nstring string_value\nbyte[] byte_array_value\nbool[] bool_array_value\nint64[] integer_array_value\nfloat64[] double_array_value\nstring[] string_array_value\n";
pub const PARAMETER_MSG: &str = "string name\nParameterValue value\n";
pub const PARAMETER_EVENT_MSG: &str = "builtin_interfaces/Time stamp\nstring node\nParameter[] new_parameters\nParameter[] changed_parameters\nParameter[] deleted_parameters\n";
