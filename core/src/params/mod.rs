//! Parameters: the ranges every number of a scene is checked against and the
//! live parameters derived from the parameter tables (the node's ROS 2
//! parameters); the simulation's own ones are set in
//! `simulation/parameters.rs`.

pub mod live;
pub mod ranges;

pub use live::{check_parameter, Described, ParameterError, ParameterSpec, ParameterValue};
pub use ranges::ParameterBound;
