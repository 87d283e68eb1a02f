//! std_msgs

use crate::builtin_interfaces::Time;
use serde::{Deserialize, Serialize};

/// std_msgs/msg/Header
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

pub const HEADER_MSG: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";

/// std_msgs/msg/ColorRGBA, each channel in [0, 1]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

pub const COLOR_RGBA_MSG: &str = "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n";
