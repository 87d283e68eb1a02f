//! Full `ros2msg` schema texts for MCAP (rosbag2 layout): the message's own
//! definition, then every dependency after a `====` line and `MSG: pkg/Type`.

use crate::builtin_interfaces::{DURATION_MSG, TIME_MSG};
use crate::diagnostic_msgs::{DIAGNOSTIC_ARRAY_MSG, DIAGNOSTIC_STATUS_MSG, KEY_VALUE_MSG};
use crate::geometry_msgs::{POINT_MSG, POSE_MSG, QUATERNION_MSG, VECTOR3_MSG};
use crate::rcl_interfaces::{PARAMETER_EVENT_MSG, PARAMETER_MSG, PARAMETER_VALUE_MSG};
use crate::rosgraph_msgs::CLOCK_MSG;
use crate::sensor_msgs::{COMPRESSED_IMAGE_MSG, POINT_CLOUD2_MSG, POINT_FIELD_MSG};
use crate::std_msgs::{COLOR_RGBA_MSG, HEADER_MSG};
use crate::visualization_msgs::{MARKER_ARRAY_MSG, MARKER_MSG, MESH_FILE_MSG, UV_COORDINATE_MSG};

const SEPARATOR: &str = "================================================================================\n";

/// A message type: its ROS name, its own text and its dependencies (name, text).
pub struct MessageSchema {
    /// e.g. `sensor_msgs/msg/PointCloud2`
    pub name: &'static str,
    pub text: &'static str,
    pub dependencies: &'static [(&'static str, &'static str)],
}

impl MessageSchema {
    /// The complete schema text (own definition, then each dependency).
    pub fn full_text(&self) -> String {
        let mut out = self.text.to_string();
        for (name, text) in self.dependencies {
            out.push_str(SEPARATOR);
            out.push_str("MSG: ");
            out.push_str(name);
            out.push('\n');
            out.push_str(text);
        }
        out
    }
}

pub const POINT_CLOUD2: MessageSchema = MessageSchema {
    name: "sensor_msgs/msg/PointCloud2",
    text: POINT_CLOUD2_MSG,
    dependencies: &[
        ("std_msgs/Header", HEADER_MSG),
        ("builtin_interfaces/Time", TIME_MSG),
        ("sensor_msgs/PointField", POINT_FIELD_MSG),
    ],
};

pub const CLOCK: MessageSchema = MessageSchema {
    name: "rosgraph_msgs/msg/Clock",
    text: CLOCK_MSG,
    dependencies: &[("builtin_interfaces/Time", TIME_MSG)],
};

pub const DIAGNOSTIC_ARRAY: MessageSchema = MessageSchema {
    name: "diagnostic_msgs/msg/DiagnosticArray",
    text: DIAGNOSTIC_ARRAY_MSG,
    dependencies: &[
        ("std_msgs/Header", HEADER_MSG),
        ("builtin_interfaces/Time", TIME_MSG),
        ("diagnostic_msgs/DiagnosticStatus", DIAGNOSTIC_STATUS_MSG),
        ("diagnostic_msgs/KeyValue", KEY_VALUE_MSG),
    ],
};

pub const PARAMETER_EVENT: MessageSchema = MessageSchema {
    name: "rcl_interfaces/msg/ParameterEvent",
    text: PARAMETER_EVENT_MSG,
    dependencies: &[
        ("builtin_interfaces/Time", TIME_MSG),
        ("rcl_interfaces/Parameter", PARAMETER_MSG),
        ("rcl_interfaces/ParameterValue", PARAMETER_VALUE_MSG),
    ],
};

pub const MARKER_ARRAY: MessageSchema = MessageSchema {
    name: "visualization_msgs/msg/MarkerArray",
    text: MARKER_ARRAY_MSG,
    dependencies: &[
        ("visualization_msgs/Marker", MARKER_MSG),
        ("std_msgs/Header", HEADER_MSG),
        ("builtin_interfaces/Time", TIME_MSG),
        ("geometry_msgs/Pose", POSE_MSG),
        ("geometry_msgs/Point", POINT_MSG),
        ("geometry_msgs/Quaternion", QUATERNION_MSG),
        ("geometry_msgs/Vector3", VECTOR3_MSG),
        ("std_msgs/ColorRGBA", COLOR_RGBA_MSG),
        ("builtin_interfaces/Duration", DURATION_MSG),
        ("sensor_msgs/CompressedImage", COMPRESSED_IMAGE_MSG),
        ("visualization_msgs/UVCoordinate", UV_COORDINATE_MSG),
        ("visualization_msgs/MeshFile", MESH_FILE_MSG),
    ],
};

/// Every message type soak speaks.
pub const ALL: [&MessageSchema; 5] = [&POINT_CLOUD2, &CLOCK, &DIAGNOSTIC_ARRAY, &PARAMETER_EVENT, &MARKER_ARRAY];

/// The schema of `pkg/msg/Type`, if soak speaks it.
pub fn named(name: &str) -> Option<&'static MessageSchema> {
    ALL.into_iter().find(|s| s.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_type_a_schema_mentions_is_defined_in_it() {
        for schema in ALL {
            let text = schema.full_text();
            for line in text.lines() {
                let Some(ty) = line.split_whitespace().next() else { continue };
                let ty = ty.trim_end_matches("[]");
                let primitive =
                    ["bool", "byte", "uint8", "int32", "uint32", "int64", "float32", "float64", "string"].contains(&ty);
                if primitive || ty.starts_with("MSG:") || ty.starts_with('=') || ty.contains('=') {
                    continue;
                }
                let defined =
                    schema.dependencies.iter().any(|(name, _)| name.ends_with(&format!("/{ty}")) || *name == ty);
                assert!(defined, "{}: type {ty} is used but not defined", schema.name);
            }
        }
    }
}
