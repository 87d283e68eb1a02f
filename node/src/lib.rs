//! soak-node: the `soak` binary's library: CLI, headless runner, PLY export,
//! validation and benchmark reports. (The ROS 2 node, MCAP and Rerun join here.)

pub mod bench;
pub mod cdr;
pub mod cli;
pub mod cloud;
pub mod control_input;
pub mod outputs;
pub mod play;
pub mod plot;
pub mod ply;
pub mod record;
pub mod replay;
pub mod report;
pub mod rerun_view;
pub mod ros;
pub mod run;
pub mod scene_arg;
pub mod stats;
