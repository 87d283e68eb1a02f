//! One output frame: the messages of one step that every output (ROS 2,
//! the recording, Rerun) takes, built once and shared.

use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::rosgraph_msgs::Clock;
use soak_msgs::sensor_msgs::PointCloud2;
use std::sync::Arc;

/// One output frame: the full-contract messages of one step, all with its stamp.
pub struct Frame {
    pub particles: Arc<PointCloud2>,
    pub wetness: Arc<PointCloud2>,
    /// `/soak/grains`, when asked for and subscribed.
    pub grains: Option<PointCloud2>,
    pub stats: DiagnosticArray,
    pub clock: Clock,
}
