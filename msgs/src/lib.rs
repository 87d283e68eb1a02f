pub use soak_core;
