//! In-process tests: the physics, samplers, statistics, scenario loading and the report layer,
//! called through the library. One test binary, so the suite links once.

mod analytic_model;
mod dependent_defaults;
mod direct_calibration;
mod figures;
mod finite;
mod flyby_frames;
mod impact_bands;
mod kick_response;
mod kick_table;
mod layering;
mod montecarlo_diffusion;
mod montecarlo_dynamics;
mod montecarlo_hybrid;
mod montecarlo_samplers;
mod montecarlo_statistics;
mod orbit_comparison;
mod orbit_ensemble;
mod orbit_flyby;
mod orbit_integrator;
mod orbit_potentials;
mod plot_output;
mod readme_defaults;
mod response_tables;
mod scenario_errors;
mod scenario_files;
mod scenario_fuzz;
mod small_samples;
mod table_agreement;
