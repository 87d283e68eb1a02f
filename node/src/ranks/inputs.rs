//! What rank 0 tells every rank at a step boundary: stop or go on, paused,
//! and the inputs it applied (parameter changes, a control cloud), so that
//! every rank applies the same at the same step.

use anyhow::{anyhow, Result};
use soak_core::params::ParameterValue;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepInputs {
    pub stop: bool,
    pub paused: bool,
    pub applied: crate::outputs::Applied,
}

const DOUBLE: u8 = 0;
const BOOL: u8 = 1;

impl StepInputs {
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![self.stop as u8, self.paused as u8];
        let put = |bytes: &[u8], out: &mut Vec<u8>| {
            out.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
            out.extend_from_slice(bytes);
        };
        out.extend_from_slice(&(self.applied.parameters.len() as u32).to_le_bytes());
        for (name, value) in &self.applied.parameters {
            put(name.as_bytes(), &mut out);
            match value {
                ParameterValue::Double(v) => {
                    out.push(DOUBLE);
                    out.extend_from_slice(&soak_core::real_to_f64(*v).to_le_bytes());
                }
                ParameterValue::Bool(b) => out.extend_from_slice(&[BOOL, *b as u8]),
            }
        }
        out.push(self.applied.control.is_some() as u8);
        if let Some(control) = &self.applied.control {
            put(control, &mut out);
        }
        out
    }

    pub fn decode(bytes: &[u8]) -> Result<Self> {
        let mut r = Reader(bytes);
        let (stop, paused) = (r.byte()? != 0, r.byte()? != 0);
        let mut parameters = Vec::new();
        for _ in 0..r.u32()? {
            let name = String::from_utf8(r.sized()?.to_vec())?;
            let value = match r.byte()? {
                DOUBLE => ParameterValue::Double(f64::from_le_bytes(r.take(8)?.try_into()?) as soak_core::Real),
                BOOL => ParameterValue::Bool(r.byte()? != 0),
                other => return Err(anyhow!("unknown parameter tag {other}")),
            };
            parameters.push((name, value));
        }
        let control = if r.byte()? != 0 { Some(r.sized()?.to_vec()) } else { None };
        Ok(Self { stop, paused, applied: crate::outputs::Applied { parameters, control } })
    }
}

struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.0.len() < n {
            return Err(anyhow!("rank 0's step message ended early"));
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Ok(head)
    }

    fn byte(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }

    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into()?))
    }

    fn sized(&mut self) -> Result<&'a [u8]> {
        let n = self.u32()? as usize;
        self.take(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(StepInputs::decode(&inputs.encode()).unwrap(), inputs);
        assert!(StepInputs::decode(&inputs.encode()[..7]).is_err());
    }
}
