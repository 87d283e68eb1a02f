//! What the node takes in: control particles and parameter changes, each
//! refused with the reason when it does not decode or does not fit.

use super::RosOutputs;
use crate::control_input::DEFAULT_MAX_CONTROL_PARTICLES as MAX_CONTROL_POINTS;
use crate::refusal::{Kind, Refusal};
use anyhow::Result;
use ros2_client::ParameterValue as RosValue;
use soak_core::params::ParameterValue;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::BoundedCloud;

impl RosOutputs {
    /// Every control cloud that arrived since the last call; a message that
    /// does not decode, or is larger than the node takes, comes back refused.
    pub fn take_control(&self) -> Vec<Result<PointCloud2, Refusal>> {
        let mut out = Vec::new();
        loop {
            match self.inlet.take_control() {
                Some(Ok(BoundedCloud::Kept(cloud))) => out.push(Ok(cloud)),
                Some(Ok(BoundedCloud::Oversized { points, data_bytes })) => out.push(Err(Refusal::new(
                    Kind::TooManyPoints,
                    format!(
                        "a cloud of {points} points ({data_bytes} data bytes) exceeds the maximum of {MAX_CONTROL_POINTS} points; its data was not read"
                    ),
                ))),
                None => return out,
                Some(Err(e)) => {
                    out.push(Err(Refusal::new(Kind::Undecodable, format!("undecodable message: {e}"))));
                    return out;
                }
            }
        }
    }
}

impl RosOutputs {
    /// Parameter changes since the last call: accepted by the services, or
    /// asked for on `/soak/parameter_updates` (to be checked by the simulation).
    pub fn take_parameter_changes(&self) -> Vec<Result<(String, ParameterValue), Refusal>> {
        let mut out: Vec<_> = self.parameter_changes.try_iter().collect();
        loop {
            match self.inlet.take_parameter_update() {
                Some(Ok(event)) => {
                    for p in event.new_parameters.iter().chain(&event.changed_parameters) {
                        out.push(from_message(&p.value).map(|v| (p.name.clone(), v)).map_err(|e| {
                            Refusal::new(Kind::WrongType, format!("/soak/parameter_updates {:?}: {e}", p.name))
                        }));
                    }
                }
                None => return out,
                Some(Err(e)) => {
                    out.push(Err(Refusal::new(
                        Kind::Undecodable,
                        format!("undecodable /soak/parameter_updates message: {e}"),
                    )));
                    return out;
                }
            }
        }
    }
}

/// A ROS parameter value as the simulation takes it (integers count as doubles).
pub(super) fn to_core(value: &RosValue) -> Result<ParameterValue, Refusal> {
    match value {
        RosValue::Double(v) => Ok(ParameterValue::Double(*v as soak_core::Real)),
        RosValue::Integer(v) => Ok(ParameterValue::Double(*v as soak_core::Real)),
        RosValue::Boolean(b) => Ok(ParameterValue::Bool(*b)),
        other => Err(Refusal::new(Kind::WrongType, format!("expected a double, got {other:?}"))),
    }
}

/// A parameter value of an rcl_interfaces message.
pub fn from_message(value: &soak_msgs::rcl_interfaces::ParameterValue) -> Result<ParameterValue, String> {
    use soak_msgs::rcl_interfaces::parameter_type as t;
    match value.kind {
        t::DOUBLE => Ok(ParameterValue::Double(value.double_value as soak_core::Real)),
        t::INTEGER => Ok(ParameterValue::Double(value.integer_value as soak_core::Real)),
        t::BOOL => Ok(ParameterValue::Bool(value.bool_value)),
        other => Err(format!("parameter type {other} is not a double or bool")),
    }
}
