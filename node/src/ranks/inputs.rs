//! What rank 0 tells every rank at a step boundary: stop or go on, paused,
//! and the inputs it applied (parameter changes, a control cloud), so that
//! every rank applies the same at the same step.

use anyhow::{Context, Result};

#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepInputs {
    pub stop: bool,
    pub paused: bool,
    pub applied: crate::outputs::Applied,
}

impl StepInputs {
    pub fn encode(&self) -> Result<Vec<u8>> {
        crate::cdr::encode(self)
    }

    pub fn decode(bytes: &[u8]) -> Result<Self> {
        crate::cdr::decode(bytes).context("rank 0's step message")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use soak_core::params::ParameterValue;

    #[test]
    fn step_inputs_come_back_as_sent() {
        let inputs = StepInputs {
            stop: false,
            paused: true,
            applied: crate::outputs::Applied {
                parameters: vec![
                    ("solver.cfl_factor".into(), ParameterValue::Double(0.5)),
                    ("x".into(), ParameterValue::Bool(true)),
                ],
                control: Some(vec![0, 1, 0, 0, 9, 9]),
            },
        };
        let bytes = inputs.encode().unwrap();
        assert_eq!(StepInputs::decode(&bytes).unwrap(), inputs);
        assert!(StepInputs::decode(&bytes[..7]).is_err());
    }
}
