//! rosgraph_msgs

use crate::builtin_interfaces::Time;
use serde::{Deserialize, Serialize};

/// rosgraph_msgs/msg/Clock
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

pub const CLOCK_MSG: &str = "builtin_interfaces/Time clock\n";
