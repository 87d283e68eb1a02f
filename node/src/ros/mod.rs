//! The ROS 2 side of `soak run`: the node and its publisher thread ([`node`]),
//! what it takes in ([`inputs`]: control particles and parameter changes), and
//! a listener the benchmark uses as a viewer ([`listener`]). The node speaks
//! one of two middlewares ([`wire`]): DDS ([`dds`], ros2-client on RustDDS, no
//! ROS install; the default), or Zenoh as rmw_zenoh does ([`zenoh`], with the
//! cargo feature `zenoh`). Here: where the node connects ([`RosEnvironment`]).
//!
//! The node honours `ROS_DOMAIN_ID` and, over DDS, `ROS_LOCALHOST_ONLY=1` /
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (loopback only).

mod dds;
mod inputs;
mod listener;
mod node;
mod wire;
#[cfg(feature = "zenoh")]
pub mod zenoh;

pub use inputs::from_message;
pub use listener::CloudListener;
pub use node::{Dropped, RosOutputs, SurfaceOutlet};

use anyhow::{anyhow, Result};

/// The middleware the node speaks (`--transport`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum TransportKind {
    /// DDS (RTPS), as the ROS 2 default middlewares: discovery by multicast on the local network.
    #[default]
    Dds,
    /// Zenoh, as rmw_zenoh (ROS 2 Kilted's tier-1 middleware): through a Zenoh router, across routed networks.
    Zenoh,
}

/// Where the node connects: the middleware and, for Zenoh, the router.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Transport {
    Dds,
    /// A Zenoh session in peer mode that connects to this router endpoint.
    Zenoh {
        router: String,
    },
}

/// The middleware options of `soak run` and `soak play`.
#[derive(clap::Args, Debug, Clone)]
pub struct TransportArgs {
    /// The middleware of the ROS 2 node (zenoh needs a soak built with the cargo feature `zenoh`).
    #[arg(long, value_enum, default_value_t = TransportKind::Dds)]
    pub transport: TransportKind,
    /// The Zenoh router the node connects to, as rmw_zenoh's sessions do (with --transport zenoh).
    #[arg(long, value_name = "ENDPOINT", default_value = DEFAULT_ZENOH_ROUTER)]
    pub zenoh_endpoint: String,
}

/// Where rmw_zenoh's router (`ros2 run rmw_zenoh_cpp rmw_zenohd`) listens by default.
pub const DEFAULT_ZENOH_ROUTER: &str = "tcp/localhost:7447";

impl TransportArgs {
    pub fn transport(&self) -> Result<Transport> {
        match self.transport {
            TransportKind::Dds => Ok(Transport::Dds),
            TransportKind::Zenoh if cfg!(feature = "zenoh") => {
                check_endpoint(&self.zenoh_endpoint)?;
                Ok(Transport::Zenoh { router: self.zenoh_endpoint.clone() })
            }
            TransportKind::Zenoh => Err(anyhow!(
                "--transport zenoh: this soak was built without Zenoh; build it with \
                 `cargo build --release -p soak-node --features zenoh`"
            )),
        }
    }
}

/// A Zenoh endpoint as `PROTOCOL/HOST:PORT`; this build speaks TCP only.
fn check_endpoint(endpoint: &str) -> Result<()> {
    let bad = |why: &str| {
        anyhow!("--zenoh-endpoint {endpoint:?}: {why}; expected tcp/HOST:PORT, e.g. {DEFAULT_ZENOH_ROUTER}")
    };
    let address = endpoint.strip_prefix("tcp/").ok_or_else(|| bad("not a TCP endpoint"))?;
    let (host, port) = address.rsplit_once(':').ok_or_else(|| bad("no port"))?;
    if host.trim_matches(['[', ']']).is_empty() {
        return Err(bad("no host"));
    }
    match port.parse::<u16>() {
        Ok(p) if p > 0 => Ok(()),
        _ => Err(bad("the port is not in 1..=65535")),
    }
}

/// Where the node connects, from the ROS environment variables.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RosEnvironment {
    pub domain_id: u16,
    pub localhost_only: bool,
    pub transport: Transport,
}

impl RosEnvironment {
    /// The environment's domain, over DDS.
    pub fn from_env() -> Result<Self> {
        Self::parse(|k| std::env::var(k).ok())
    }

    /// The environment's domain, over the middleware the arguments ask for.
    pub fn from_env_and(args: &TransportArgs) -> Result<Self> {
        Ok(Self { transport: args.transport()?, ..Self::from_env()? })
    }

    pub fn parse(get: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let domain_id = match get("ROS_DOMAIN_ID").filter(|v| !v.trim().is_empty()) {
            None => 0,
            Some(v) => match v.trim().parse::<u16>() {
                Ok(d) if d <= 232 => d,
                _ => return Err(anyhow!("ROS_DOMAIN_ID={v}: expected an integer in 0..=232")),
            },
        };
        let localhost_only = get("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1")
            || get("ROS_AUTOMATIC_DISCOVERY_RANGE").is_some_and(|v| v.trim().eq_ignore_ascii_case("LOCALHOST"));
        Ok(Self { domain_id, localhost_only, transport: Transport::Dds })
    }

    /// How the node is reached, for its start-up line.
    pub fn describe(&self) -> String {
        match &self.transport {
            Transport::Dds => format!(
                "on DDS domain {}{}",
                self.domain_id,
                if self.localhost_only { " (localhost only)" } else { "" }
            ),
            Transport::Zenoh { router } => format!("over Zenoh on domain {}, router {router}", self.domain_id),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn environment_is_read_and_checked() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            RosEnvironment::parse(|k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string()))
        };
        let default = RosEnvironment { domain_id: 0, localhost_only: false, transport: Transport::Dds };
        assert_eq!(env(&[]).unwrap(), default);
        assert_eq!(env(&[("ROS_DOMAIN_ID", "42"), ("ROS_LOCALHOST_ONLY", "1")]).unwrap().domain_id, 42);
        assert!(env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "localhost")]).unwrap().localhost_only);
        let e = env(&[("ROS_DOMAIN_ID", "banana")]).unwrap_err().to_string();
        assert!(e.contains("0..=232"), "{e}");
        assert!(env(&[("ROS_DOMAIN_ID", "300")]).is_err());
    }

    #[test]
    fn zenoh_endpoints_are_checked() {
        for good in ["tcp/localhost:7447", "tcp/10.0.0.2:7447", "tcp/[::1]:7447"] {
            assert!(check_endpoint(good).is_ok(), "{good}");
        }
        for (bad, why) in [
            ("udp/localhost:7447", "not a TCP endpoint"),
            ("tcp/localhost", "no port"),
            ("tcp/:7447", "no host"),
            ("tcp/localhost:70000", "1..=65535"),
            ("tcp/localhost:0", "1..=65535"),
        ] {
            let e = check_endpoint(bad).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains("tcp/HOST:PORT"), "{bad}: {e}");
        }
    }

    #[test]
    fn zenoh_needs_the_feature_or_is_taken() {
        let args = TransportArgs { transport: TransportKind::Zenoh, zenoh_endpoint: DEFAULT_ZENOH_ROUTER.into() };
        match args.transport() {
            Ok(t) => assert!(cfg!(feature = "zenoh") && t == Transport::Zenoh { router: DEFAULT_ZENOH_ROUTER.into() }),
            Err(e) => assert!(!cfg!(feature = "zenoh") && e.to_string().contains("--features zenoh"), "{e}"),
        }
    }
}
