//! soak-node: the `soak` binary's library: CLI, headless runner, PLY export,
//! validation and benchmark reports, the ROS 2 node, MCAP recording and Rerun.

pub mod bench;
pub mod cdr;
pub mod cloud;
pub mod commands;
pub mod control_input;
pub mod docs;
pub mod frame;
pub mod fuzz;
pub mod grains;
pub mod live_schedule;
pub mod mcap;
pub mod outputs;
pub mod play;
pub mod plot;
pub mod ply;
#[cfg(feature = "mpi")]
pub mod ranks;
pub mod refusal;
pub mod report;
pub mod rerun_view;
pub mod ros;
pub mod run;
pub mod scene_arg;
pub mod stats;
pub mod surface;
pub mod topics;
