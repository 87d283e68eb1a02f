//! The node's topics, once: name, message type, direction and QoS. The ROS
//! side creates its publishers and subscriptions from these, the recorder names
//! its channels after them, and `soak docs` lists them.

use ros2_client::qos::{History, Reliability, WhenFull};
use ros2_client::QosProfile;

/// How a topic's messages travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Qos {
    /// Offered reliable, so that both sensor-data (best effort) and reliable
    /// readers match; keep last 1 and never waiting: a reader that falls behind
    /// gets the newest cloud and never holds the publisher.
    Clouds,
    /// Reliable, keep last 10 (statistics out, inputs in).
    Reliable,
    /// Best effort, keep last 1.
    BestEffort,
}

impl Qos {
    pub fn profile(self) -> QosProfile {
        match self {
            Qos::Clouds => QosProfile::subscription_default()
                .reliability(Reliability::Reliable { when_full: WhenFull::Fail })
                .history(History::KeepLast { depth: 1 }),
            Qos::Reliable => QosProfile::publisher_default().history(History::KeepLast { depth: 10 }),
            Qos::BestEffort => QosProfile::subscription_default()
                .reliability(Reliability::BestEffort)
                .history(History::KeepLast { depth: 1 }),
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            Qos::Clouds => "reliable, keep last 1, never waits (best-effort and reliable readers match)",
            Qos::Reliable => "reliable, keep last 10",
            Qos::BestEffort => "best effort, keep last 1",
        }
    }
}

/// One topic of the node.
#[derive(Clone, Copy, Debug)]
pub struct Topic {
    /// The full ROS name, e.g. `/soak/particles/live`.
    pub name: &'static str,
    /// ROS package and message type.
    pub message: (&'static str, &'static str),
    /// Whether the node reads it (otherwise it publishes it).
    pub inbound: bool,
    pub qos: Qos,
    /// When it carries something, for the docs.
    pub when: &'static str,
}

impl Topic {
    /// Namespace and base name, as `ros2_client::Name` takes them.
    pub fn split(&self) -> (&'static str, &'static str) {
        match self.name.rsplit_once('/') {
            Some(("", base)) => ("/", base),
            Some((namespace, base)) => (namespace, base),
            None => ("/", self.name),
        }
    }
}

const CLOUD: (&str, &str) = ("sensor_msgs", "PointCloud2");

pub const PARTICLES: Topic = Topic {
    name: "/soak/particles",
    message: CLOUD,
    inbound: false,
    qos: Qos::Clouds,
    when: "every output frame (the scene's output.interval_s of simulated time); recorded",
};
pub const LIVE: Topic = Topic {
    name: "/soak/particles/live",
    message: CLOUD,
    inbound: false,
    qos: Qos::Clouds,
    when: "up to --publish-hz of wall time, at most once a step (the boundary nearest each due time), only while some node subscribes; not recorded",
};
pub const WETNESS: Topic = Topic {
    name: "/soak/wetness",
    message: CLOUD,
    inbound: false,
    qos: Qos::Clouds,
    when: "every output frame; recorded",
};
pub const GRAINS: Topic = Topic {
    name: "/soak/grains",
    message: CLOUD,
    inbound: false,
    qos: Qos::Clouds,
    when: "with --grains N: every output frame, N grains per granular particle (thesis 5.3.2), only while some node subscribes; not recorded",
};
pub const SURFACE: Topic = Topic {
    name: "/soak/surface",
    message: ("visualization_msgs", "MarkerArray"),
    inbound: false,
    qos: Qos::Clouds,
    when: "every output frame the mesher finishes (it skips frames while busy), one TRIANGLE_LIST marker per fluid, granular and porous material (ns = material), only while some node subscribes; recorded with --record-surface",
};
pub const STATS: Topic = Topic {
    name: "/soak/stats",
    message: ("diagnostic_msgs", "DiagnosticArray"),
    inbound: false,
    qos: Qos::Reliable,
    when: "every output frame; recorded",
};
pub const CLOCK: Topic = Topic {
    name: "/clock",
    message: ("rosgraph_msgs", "Clock"),
    inbound: false,
    qos: Qos::BestEffort,
    when: "every output frame; recorded",
};
pub const CONTROL: Topic = Topic {
    name: "/soak/control_particles",
    message: CLOUD,
    inbound: true,
    qos: Qos::Reliable,
    when: "control particles from other nodes; each accepted one recorded at the step it was applied",
};
pub const PARAMETER_UPDATES: Topic = Topic {
    name: "/soak/parameter_updates",
    message: ("rcl_interfaces", "ParameterEvent"),
    inbound: true,
    qos: Qos::Reliable,
    when: "parameter changes from other nodes; each accepted one recorded at the step it was applied",
};

/// Every topic of the node.
pub const ALL: [Topic; 9] = [PARTICLES, LIVE, WETNESS, GRAINS, SURFACE, STATS, CLOCK, CONTROL, PARAMETER_UPDATES];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_split_as_ros_takes_them() {
        assert_eq!(LIVE.split(), ("/soak/particles", "live"));
        assert_eq!(PARTICLES.split(), ("/soak", "particles"));
        assert_eq!(CLOCK.split(), ("/", "clock"));
    }
}
