//! Tests of the built `erasure` binary and of the files it writes: commands, faults,
//! checkpoints, job arrays, scans, provenance. One test binary, so the suite links once.

#[path = "../common/mod.rs"]
mod common;

mod analytic_command;
mod checkpoints;
mod faults;
mod job_arrays;
mod montecarlo_output;
mod orbit_checkpoints;
mod orbit_commands;
mod provenance;
mod rare_events;
mod response_tables;
mod scan;
mod scenario_overrides;
