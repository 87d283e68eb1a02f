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
