//! The commands of the `railimpact` binary: each reads a scenario, calls the physics and writes
//! its outputs through [`crate::output`]. The CLI parsing itself lives in `main.rs`.

pub mod run_signal;
pub mod scenario_cmd;
