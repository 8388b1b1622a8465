//! The command-line tool: argument parsing and one function per command ([`cli`]), the per-stage timing
//! of `eyeglare bench` ([`stage_timing`]) and the scatter budget ([`scatter`]).

pub mod cli;
pub mod scatter;
pub mod stage_timing;
