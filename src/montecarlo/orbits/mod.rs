//! The orbit ensemble: resonant stars integrated through a sampled subhalo population, the
//! end-to-end check of the pendulum Monte Carlo (docs/design.md 2.8).
//!
//! # One star
//!
//! Star i draws from `rng::star_stream(seed, i)`, as the pendulum ensemble's star i does
//! (`montecarlo::star`): its initial pendulum point (theta, x) (`[ensemble] initial`: the
//! island centre, uniform over the island, or a libration amplitude), then the first waiting
//! time E ~ Exp(1), t_1 = E/Gamma. From there its draws are its own: for each encounter with
//! t_enc in (0, duration], the mass M (`MassSampler::sample_by_exponential`), the speed u from
//! the flux-weighted law (`FluxSpeedSampler`), the direction of u from the Fisher law about
//! -e_phi with xi = u v_*/sigma^2, azimuth uniform (`relative_velocity_direction`), the impact
//! point uniform on the disc of radius b_max perpendicular to u (`unit_disc_point` in
//! `perpendicular_basis(u_hat)`), then the next waiting time. The population is the scenario's
//! with the cuts `[orbits] mass_min_msun` and `impact_parameter_max_kpc`, so the rate is
//! `SubhaloPopulation::encounter_rate` of the cut population, Gamma = N_loc(M >= cut) <u>
//! pi b_cut^2: the same formula `erasure run` uses.
//!
//! The pendulum point becomes a phase-space state: slow angle theta + pi, so azimuth
//! phi = (theta + pi)/2 at t = 0 with the bar's major axis along x; L_z = n_phi (I_res + x) on
//! the halo's circular orbit of that L_z (v_R = v_z = 0, z = 0). The island centre is the
//! flyby star of docs/design.md 2.6 with dv = 0. Co-rotation only (n_phi = 2).
//!
//! # The encounters
//!
//! Each subhalo is a straight-line Plummer (or Hernquist) sphere (`orbit::potential::
//! MovingSubhalo`) acting over t_enc +- 2 K tau, tau = sqrt(b^2 + r_s^2)/u, K =
//! `[orbits] crossing_times`: at full strength for |t - t_enc| <= K tau, switched off smoothly
//! over K tau < |t - t_enc| < 2 K tau (`orbit::potential::Switched` with `Taper::Smooth`, a
//! C-infinity step, where the kick response uses `Taper::CosSquared`, whose second derivative
//! jumps at the taper's ends), so no switch kicks the star. (Measured before the step caps were
//! thinned, when they set the step count, the two tapers cost the same: 78453 and 78307
//! evaluations per star.)
//!
//! Before t = 0 (`[orbits] lead_in_gyr`, default 2 Gyr). An encounter soon after t = 0 has a
//! window opening before it (at density 10, 93% of those in the first Gyr: 2 K tau is 1.6 Gyr
//! for b = 25 kpc at 300 km/s). Its window may open as early as t = -lead_in (it is shortened
//! symmetrically only beyond that); such subhaloes are placed at t = 0 from the initial state,
//! and the orbit through them before t = 0 is integrated backwards from that state, so the star
//! is at its pendulum point at t = 0 and X counts every encounter's torque from its window's
//! opening, each kick whole, as the pendulum counts it (L_z, the escape criterion and the aim
//! are read from t = 0 on). Shortening every window to open at t = 0 instead (lead-in 0, as
//! before) costs, measured with `cargo run --release --locked --example orbit_window_start --
//! scenarios/orbit_comparison.toml 500 48`: in the impulse approximation (each kick times the
//! share of its straight-line impulse its window keeps) 0.239 of the first Gyr's sum of squared
//! kicks and 0.035 of the whole 8 Gyr's; from the orbits themselves (48 stars, the same draws)
//! <X^2> is 1.32, 0.83, 0.95 and 0.99 times the lead-in-2 value at 0.25, 0.5, 0.75 and 1 Gyr:
//! the slow encounters, switched on over a fraction of their crossing time, kick the star
//! themselves, and it settles only after a Gyr. With lead-in 2 Gyr the impulse proxy loses 0.011
//! of the first Gyr and 0.0025 of the run, and the orbits' <X^2> moves by at most 0.0014 of
//! itself from lead-in 1 Gyr to 4 Gyr; it costs no measurable time (6 s for the 48 stars over the
//! first Gyr at either).
//!
//! Truncation error. For a fixed point the perpendicular force of the line is
//! F(t) ~ (1 + (t/tau)^2)^(-3/2); its integral beyond |t| > k tau is a fraction
//! 1 - k/sqrt(1 + k^2) <= 1/(2 k^2) of the whole, and the parallel force's integral over a
//! symmetric window is 0. The taper keeps all of |t| <= K tau and nothing beyond 2 K tau, so
//! the impulse missed lies between 1 - 2K/sqrt(1 + 4K^2) and 1 - K/sqrt(1 + K^2)
//! ([`missed_impulse_bounds`]; test `window_truncation_is_bounded` integrates the switched
//! force). At the default K = 10 that is at most 5.0e-3 of each kick (1.0e-2 of its square).
//!
//! Geometry. The line passes at b_vec from where the star is predicted to be at t_enc. The
//! subhalo is placed at t_p, the last multiple of 20 Myr before its window opens
//! (`star::placement_interval`; its force is 0 until the window opens, and the integration
//! stops once per interval rather than once per encounter), from the star's state then, with
//! the prediction that the star co-rotates with the bar: x_pred = R_z(Omega_p (t_enc - t_p))
//! x(t_p), v_pred likewise. u_hat and b_vec are laid out in the local frame (e_R, e_phi, e_z) of
//! x_pred, and the subhalo moves with w = u + v_pred in the Galactic frame. The prediction
//! misses by the star's epicycle and libration over the window; each star records
//! |x(t_enc) - x_pred| (kpc and in units of b), which the report prints.
//!
//! Frames (`[subhaloes] kick`): `fixed_centre` is the inertial frame with the Galactic centre
//! fixed (the star feels host + subhaloes); `tidal` is the Galactic-centre frame, the rigid
//! Galaxy falling freely towards each subhalo (`orbit::potential::CentreFrame`: the star feels
//! a_sub(x) - a_sub(0)), as `orbit::flyby` does for one subhalo.
//!
//! Integration: one DOP853 system (`[orbits] tolerance`) of (x, v, X), X' = (x x a_sub)_z /
//! n_phi the subhaloes' torque on the slow action: X is the orbit's "sum of kicks", what
//! D = <X^2>/(2t) is built from, as `erasure run` builds D from its kick sums. Each window's
//! placement time is an event of the integrator (`Dop853::integrate_with_events`), where the
//! subhaloes are placed and the expired ones dropped; steps are capped at tau/3 within 3 tau
//! of each closest approach where that cap is below the natural step
//! (`star::STEP_WINDOW_CROSSINGS`). The tolerance is converged: 1e-10 instead of 1e-8 moves
//! the torque sums by 9e-8 of their largest value (test `the_orbit_is_converged_in_tolerance`).
//!
//! # Escape
//!
//! Slow angle 2 (phi - Omega_p t), phi = atan2(y, x), relative to the bar's major axis (the
//! bar's potential minimum), unwrapped along samples every `[orbits] sample_interval_myr` and at
//! the output times; the stable point is pi, the unstable points 0 and 2 pi. A star has
//! escaped (first passage, `run`'s "escaped") at the first sample where its unwrapped slow angle
//! is outside the libration interval (0, 2 pi); it is untrapped at an output time (`run`'s
//! "untrapped", outside now) when the unwrapped angle is outside (0, 2 pi) then. A star that
//! leaves and is re-trapped about another stable point 2 pi k + pi counts as untrapped, where
//! the pendulum (whose angle is wrapped) counts it trapped: the one difference of the two.
//!
//! Reproducibility: a star's orbit depends only on the seed and its index; the ensemble is
//! collected in star order, so any thread count gives the same bits.

pub mod star;

pub use star::{
    OrbitStar, PlannedEncounter, draw_star, integrate_star, phase_space_state, plan_encounters,
    run_star,
};

use crate::montecarlo::ensemble::output_times;
use crate::montecarlo::star::Initial;
use crate::montecarlo::statistics::{PowerSums, TimeSample, mean_square};
use crate::orbit::dop853::IntegrationError;
use crate::orbit::potential::HostGalaxy;
use crate::resonance::Resonance;
use crate::subhalo::{KickFrame, SubhaloPopulation};
use rayon::prelude::*;

/// Everything one orbit ensemble needs, internal units.
#[derive(Clone, Debug)]
pub struct OrbitEnsembleSpec {
    pub host: HostGalaxy,
    /// The co-rotation resonance of the host's bar.
    pub resonance: Resonance,
    /// The scenario's population with the mass and impact-parameter cuts applied.
    pub population: SubhaloPopulation,
    pub frame: KickFrame,
    pub initial: Initial,
    pub seed: u64,
    pub stars: u64,
    pub duration: f64,
    pub output_interval: f64,
    /// K: full strength within K tau of closest approach, nothing beyond 2 K tau.
    pub crossing_times: f64,
    /// rtol = atol of DOP853.
    pub tolerance: f64,
    /// The longest gap between slow-angle samples, internal time.
    pub sample_interval: f64,
    /// How long before t = 0 a window may open, internal time (module docs).
    pub lead_in: f64,
}

impl OrbitEnsembleSpec {
    /// The output times (as `erasure run`'s: k * interval, then the duration).
    pub fn output_times(&self) -> Vec<f64> {
        output_times(self.duration, self.output_interval)
    }

    /// The slow-angle sample times: j * sample_interval (j >= 1) below the duration, and every
    /// output time, sorted.
    pub fn sample_times(&self) -> Vec<f64> {
        let mut times = self.output_times();
        let mut j = 1u64;
        loop {
            let t = j as f64 * self.sample_interval;
            if t >= self.duration {
                break;
            }
            times.push(t);
            j += 1;
        }
        times.sort_by(f64::total_cmp);
        times.dedup();
        times
    }

    /// Gamma of the cut population at r_res, per internal time.
    pub fn encounter_rate(&self) -> f64 {
        self.population.encounter_rate(self.resonance.radius)
    }

    /// Gamma x duration: the encounters a star expects.
    pub fn expected_encounters(&self) -> f64 {
        self.encounter_rate() * self.duration
    }
}

/// The fraction of a straight-line impulse the switched window misses (module docs): between
/// 1 - 2K/sqrt(1 + 4K^2) (nothing missed inside 2 K tau) and 1 - K/sqrt(1 + K^2) (all missed
/// beyond K tau), both ~ 1/(8 K^2) and 1/(2 K^2) for large K.
pub fn missed_impulse_bounds(crossing_times: f64) -> (f64, f64) {
    let missed = |k: f64| 1.0 - k / (1.0 + k * k).sqrt();
    (missed(2.0 * crossing_times), missed(crossing_times))
}

/// A star whose orbit could not be integrated.
#[derive(Debug, thiserror::Error)]
#[error("star {index}: {error}")]
pub struct StarFailure {
    pub index: u64,
    pub error: IntegrationError,
}

/// Every star of `spec` on `threads` worker threads (None: rayon's default), in star order;
/// `progress` is called once per finished star, from any thread.
pub fn run(
    spec: &OrbitEnsembleSpec,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<Result<Vec<OrbitStar>, StarFailure>, rayon::ThreadPoolBuildError> {
    let indices: Vec<u64> = (0..spec.stars).collect();
    run_indices(spec, &indices, threads, progress, &|| false)
}

/// The stars `indices` of `spec` on `threads` worker threads, in the order of `indices`;
/// `progress` once per finished star. A star not yet started when `stop` returns true is left
/// out (the checkpointed run saves the others and runs it later: a star's orbit depends only
/// on the seed and its index).
pub fn run_indices(
    spec: &OrbitEnsembleSpec,
    indices: &[u64],
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Result<Vec<OrbitStar>, StarFailure>, rayon::ThreadPoolBuildError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build()?;
    let stars: Result<Vec<Option<OrbitStar>>, StarFailure> = pool.install(|| {
        indices
            .par_iter()
            .map(|&index| {
                if stop() {
                    return Ok(None);
                }
                let star = run_star(spec, index).map_err(|error| StarFailure { index, error });
                progress();
                star.map(Some)
            })
            .collect()
    });
    Ok(stars.map(|s| s.into_iter().flatten().collect()))
}

/// The ensemble reduced (internal units): the measurements at every output time and what the
/// stars met.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitSummary {
    /// From the torque sums X: D = <X^2>/(2t), the escaped and untrapped fractions.
    pub series: Vec<TimeSample>,
    /// <Delta I^2>/(2t) with Delta I = (L_z(t) - L_z(0))/n_phi, the star's own libration
    /// included (value, stderr or NaN below 2 stars).
    pub action_diffusion: Vec<(f64, f64)>,
    pub stars: u64,
    pub encounters: u64,
    /// Encounters with t_enc inside the run, whose aim was checked.
    pub placed: u64,
    /// sqrt(mean (|x(t_enc) - x_pred|/b)^2) and its largest value; the same in kpc.
    pub mismatch_rms: f64,
    pub mismatch_max: f64,
    pub mismatch_rms_kpc: f64,
    pub mismatch_max_kpc: f64,
    pub most_active: u64,
    pub evaluations: u64,
    /// Escape times of the escaped stars, in star order.
    pub escape_times: Vec<f64>,
}

/// Reduce the stars (in star order) at `times`, the spec's output times.
pub fn summarise(stars: &[OrbitStar], times: &[f64]) -> OrbitSummary {
    let mut series = Vec::with_capacity(times.len());
    let mut action_diffusion = Vec::with_capacity(times.len());
    for (k, &t) in times.iter().enumerate() {
        let (mut torque, mut action) = (PowerSums::new(), PowerSums::new());
        let (mut escaped, mut untrapped) = (0, 0);
        for s in stars {
            torque.add(s.torque_sums[k]);
            action.add(s.action_changes[k]);
            escaped += s.escaped[k] as u64;
            untrapped += s.untrapped[k] as u64;
        }
        if let Ok(sample) = TimeSample::new(t, &torque, escaped, untrapped) {
            series.push(sample);
        }
        if let Ok(e) = mean_square(&action) {
            action_diffusion.push((
                e.value / (2.0 * t),
                e.stderr.map_or(f64::NAN, |s| s / (2.0 * t)),
            ));
        }
    }
    let placed: u64 = stars.iter().map(|s| s.placed).sum();
    let rms = |sum: f64| {
        if placed > 0 {
            (sum / placed as f64).sqrt()
        } else {
            f64::NAN
        }
    };
    OrbitSummary {
        series,
        action_diffusion,
        stars: stars.len() as u64,
        encounters: stars.iter().map(|s| s.encounters).sum(),
        placed,
        mismatch_rms: rms(stars.iter().map(|s| s.mismatch_sum_sq).sum()),
        mismatch_max: stars.iter().map(|s| s.mismatch_max).fold(0.0, f64::max),
        mismatch_rms_kpc: rms(stars.iter().map(|s| s.mismatch_sum_sq_kpc).sum()),
        mismatch_max_kpc: stars.iter().map(|s| s.mismatch_max_kpc).fold(0.0, f64::max),
        most_active: stars.iter().map(|s| s.most_active).max().unwrap_or(0),
        evaluations: stars.iter().map(|s| s.evaluations).sum(),
        escape_times: stars.iter().filter_map(|s| s.escape_time).collect(),
    }
}
