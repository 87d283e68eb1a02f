//! builtin_interfaces

use serde::{Deserialize, Serialize};

/// builtin_interfaces/msg/Time
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// The time `seconds` after the epoch (negative and non-finite values clamp to 0).
    pub fn from_secs_f64(seconds: f64) -> Self {
        if !seconds.is_finite() || seconds <= 0.0 {
            return Self::default();
        }
        let sec = seconds.floor().min(i32::MAX as f64);
        let nanosec = (((seconds - sec) * 1e9).round() as u32).min(999_999_999);
        Self { sec: sec as i32, nanosec }
    }

    pub fn as_secs_f64(self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }

    /// Nanoseconds since the epoch (MCAP log and publish times).
    pub fn as_nanos(self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
    }
}

pub const TIME_MSG: &str = "int32 sec\nuint32 nanosec\n";

/// builtin_interfaces/msg/Duration
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

pub const DURATION_MSG: &str = "int32 sec\nuint32 nanosec\n";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_round_trip() {
        let t = Time::from_secs_f64(12.345678901);
        assert_eq!(t.sec, 12);
        assert!((t.as_secs_f64() - 12.345678901).abs() < 1e-9);
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::default());
        assert_eq!(Time::from_secs_f64(1.9999999999).nanosec, 999_999_999);
    }
}
