//! MCAP files: writing recordings ([`write`]), reading them safely
//! ([`read`]), rewriting a damaged one whole ([`recover`]) and re-simulating
//! one against its frames ([`replay`]).

pub mod read;
pub mod recover;
pub mod replay;
pub mod write;

/// The 8 bytes an MCAP file starts (and ends) with.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
