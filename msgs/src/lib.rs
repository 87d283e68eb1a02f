//! soak-msgs: the ROS 2 messages the soak node speaks, as serde structs whose
//! field order matches their `.msg` definitions (so any CDR serializer encodes
//! them as ROS does), the `.msg` schema text for MCAP recordings, and a typed,
//! bounds-checked PointCloud2 writer and reader.

pub mod bounded_cloud;
pub mod builtin_interfaces;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod pointcloud;
pub mod rcl_interfaces;
pub mod rosgraph_msgs;
pub mod schema;
pub mod sensor_msgs;
mod seq_bytes;
pub mod std_msgs;
pub mod type_hash;
pub mod visualization_msgs;

pub use bounded_cloud::BoundedCloud;
pub use pointcloud::{CloudError, CloudReader, CloudWriter, FieldType};
