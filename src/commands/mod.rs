//! One file per command: load the scenario, call the library, hand results to a writer.

pub mod analytic;
pub mod flyby;
pub mod kick_response;
pub mod run;
