//! The orbit ensemble's speed (`erasure orbits`, `montecarlo::orbits`): the same stars
//! integrated without subhaloes and through their sampled encounters, on the same threads in
//! the same process, so the ratio of the two times per star is the cost of the population.
//!
//! `cargo run --release --locked --example orbit_ensemble_speed -- STARS [THREADS] [KEY=VALUE ...]`
//! (the fiducial scenario with `--set`-style overrides, e.g. `orbits.impact_parameter_max_kpc=25`).
//! Prints the CPU time per star (all threads' CPU time over the stars: what a busy machine does
//! not inflate), the ratio to an unperturbed orbit,
//! encounters and force evaluations per star, the most subhaloes acting at once, and the time
//! 2000 stars x the scenario's duration would take on THREADS threads at that rate.
use erasure::montecarlo::orbits;
use std::time::Instant;

/// CPU time of the whole process (all threads), user + system, s.
fn cpu_seconds() -> f64 {
    // SAFETY: getrusage writes into the zeroed struct it is given.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        libc::getrusage(libc::RUSAGE_SELF, &mut usage);
        usage
    };
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let stars: u64 = args
        .get(1)
        .map_or(8, |a| a.parse().expect("STARS: an integer"));
    let threads: usize = args
        .get(2)
        .map_or(2, |a| a.parse().expect("THREADS: an integer"));
    let overrides: Vec<erasure::scenario::Override> = args
        .iter()
        .skip(3)
        .map(|a| erasure::scenario::parse_assignment(a).expect("KEY=VALUE"))
        .collect();
    let scenario = erasure::scenario::load(None)
        .unwrap()
        .with_overrides(&overrides)
        .expect("valid overrides");
    let mut spec = erasure::report::orbit_ensemble::spec(&scenario).unwrap();
    spec.stars = stars;
    let mut quiet = spec.clone();
    quiet.population.density_scale = 0.0;
    // (wall seconds, CPU seconds of every thread of the process) of one ensemble
    let time = |spec: &orbits::OrbitEnsembleSpec| {
        let (start, cpu) = (Instant::now(), cpu_seconds());
        let result = orbits::run(spec, Some(threads), &|| {}).unwrap().unwrap();
        ((start.elapsed().as_secs_f64(), cpu_seconds() - cpu), result)
    };
    let ((wall_quiet, t_quiet), quiet_stars) = time(&quiet);
    let ((wall_full, t_full), full_stars) = time(&spec);
    let per = |t: f64| t / stars as f64;
    let summary = orbits::summarise(&full_stars, &spec.output_times());
    let quiet_summary = orbits::summarise(&quiet_stars, &spec.output_times());
    println!(
        "{stars} stars x {:.2} Gyr on {threads} threads, cuts M >= {:.3e} M_sun, b <= {} kpc, K = {}, tolerance {:e}",
        erasure::units::to_gyr(spec.duration),
        spec.population.mass_function.mass_min,
        spec.population.max_impact_parameter,
        spec.crossing_times,
        spec.tolerance
    );
    println!(
        "unperturbed: {:.4} CPU s per star ({:.3} s wall for all), {:.0} evaluations per star",
        per(t_quiet),
        wall_quiet,
        quiet_summary.evaluations as f64 / stars as f64
    );
    println!(
        "perturbed:   {:.4} CPU s per star ({:.3} s wall for all), {:.0} evaluations per star, ratio {:.1} to unperturbed",
        per(t_full),
        wall_full,
        summary.evaluations as f64 / stars as f64,
        t_full / t_quiet
    );
    println!(
        "encounters per star {:.1} (expected {:.1}), most subhaloes at once {}",
        summary.encounters as f64 / stars as f64,
        spec.expected_encounters(),
        summary.most_active
    );
    println!(
        "aim mismatch |x(t_enc) - x_pred|/b: rms {:.3e}, max {:.3e}; in kpc: rms {:.3}, max {:.3}",
        summary.mismatch_rms,
        summary.mismatch_max,
        summary.mismatch_rms_kpc,
        summary.mismatch_max_kpc
    );
    if let Some(last) = summary.series.last() {
        println!(
            "escaped at the end {:.3}, D {:.3e} (kpc km/s)^2/Gyr",
            last.escaped.value,
            erasure::units::per_time_unit_to_per_gyr(last.diffusion.value)
        );
    }
    println!(
        "2000 stars would take {:.1} min on {threads} free cores",
        per(t_full) * 2000.0 / threads as f64 / 60.0
    );
}
