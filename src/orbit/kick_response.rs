//! Which encounters really kick: the impulse calibrated from test-particle orbits
//! (docs/design.md 2.7).
//!
//! Over the part of encounter space that carries D_II (M from 1e8 to 1e10 M_sun, b log-spaced
//! from 1 kpc to b_max, |u| at quantiles of the flux-weighted speed law u f(u)), each (M, b, u)
//! cell flies `samples` subhaloes past the resonant star of docs/design.md 2.6 (analytic or Ferrers
//! bar), in the inertial frame (Galactic centre fixed, the paper) and in the Galactic-centre
//! frame (the star feels a_sub(x) - a_sub(0), where the `tidal` kick is defined), and compares
//! the measured change of the slow action with the impulse of that frame (the star's
//! straight-line impulse, or the tidal impulse `flyby::tidal_impulse`).
//!
//! # One encounter
//!
//! Draws, in this order, from the cell's stream (below): the direction of u from the Fisher law
//! about -e_phi with xi = u v_*/sigma^2 (`subhalo::velocity::relative_velocity_direction`:
//! U, then pairs (U, U) until a point of the unit disc), the impact azimuth in the plane
//! perpendicular to u (pairs (U, U) until a point of the unit disc, normalised; basis
//! `perpendicular_basis(u_hat)`), and the phase U of the encounter within one libration
//! period. Both frames use the same draws (a paired comparison).
//!
//! With tau = sqrt(b^2 + r_s^2)/u, the cell's K is tau_lib/tau clamped to
//! [`min_crossing_times`, `crossing_times`] (default [2, 40]): the read-out starts K tau after
//! the encounter, and the linearised back-propagation below holds over about one libration
//! period, not over many (over 4-9 periods the star's own libration shears the phases and the
//! read-out of an exact impulse drifts by 20%: R of the slow cell (1e10 M_sun, 19.5 kpc,
//! 207 km/s) was 0.045 at K = 40 and 0.034, 0.031, 0.030 at K = 20, 10, 5, the same draws).
//! The star starts at t = 0 from the
//! state of docs/design.md 2.6 (speed v_c(r_res) + dv); the encounter's closest approach is at
//! t_enc = U tau_lib + K tau, so the slow angle at t_enc is spread over a libration. The
//! convergence test measures each flyby again with K/2 about the same t_enc (so the star is at
//! the same phase when the subhalo passes). The
//! subhalo's line is placed at the star's state at t_enc in the local frame (e_R, e_phi, e_z):
//! separation b_vec + u (t - t_enc) from the star's linearly extrapolated position, Galactic
//! velocity w = u + v_star(t_enc). The subhalo acts on [t_enc - K tau, t_enc + K tau] only,
//! at full strength for |t - t_enc| <= K tau/2 and tapered by cos^2 to zero over the outer
//! halves (`orbit::potential::Switched` with `Taper::CosSquared`): symmetric, so the parallel force's impulse cancels as on the infinite
//! line (a subhalo left on after t_enc + K tau would add a one-sided tail ~ 1/(2K) of the
//! impulse in the inertial frame), smooth, so switching it does not kick the star (for a
//! subhalo nearly at rest in the Galaxy, u ~ v_*, an abrupt switch does), and the measurement
//! afterwards is free of it.
//!
//! Three orbits are integrated together from t_enc - K tau (one 18-component DOP853 system,
//! so they take the same steps and the error of their differences scales with the
//! differences, not with L_z): the perturbed orbit, the unperturbed one, and the unperturbed
//! one kicked at t_enc by the exact impulse Delta v of the frame (the star's straight-line
//! impulse, or the tidal impulse `flyby::tidal_impulse`), integrated on to the same end.
//!
//! # The measured Delta I
//!
//! The difference of the perturbed (or impulse-kicked) and the unperturbed orbit is read at 96
//! times spread evenly over three radial periods P_r = 2 pi/kappa after t_enc + K tau:
//! delta_x = Delta L_z / n_phi and delta_theta = n_phi Delta phi (the slow angle's difference).
//! Each pair is propagated back to t_enc with the pendulum's linearised flow about the stable
//! point (docs/design.md 2.2; H = alpha x^2/2 - epsilon cos theta, alpha < 0, stable point
//! theta = pi): delta_theta' = -|alpha| delta_x, delta_x' = epsilon delta_theta, a rotation at
//! omega = sqrt(|alpha| epsilon) of (delta_x, delta_y), delta_y = (omega/|alpha|) delta_theta,
//!
//! ```text
//! delta_x0 = delta_x cos(omega s) - delta_y sin(omega s),
//! delta_y0 = delta_x sin(omega s) + delta_y cos(omega s),     s = t - t_enc,
//! ```
//!
//! with omega = 2 pi / tau_lib, tau_lib measured on the unperturbed orbit (the model's if the
//! orbit holds fewer than two librations) and |alpha| the model's; then averaged with a Hann
//! window over the three radial periods. The average removes the star's fast epicyclic
//! oscillation of L_z and phi (the kick changes the epicycle too): a Hann window of three
//! periods has nulls at kappa and 2 kappa and leaves < 1% of a line at kappa +- omega (one
//! plain period would leave omega/kappa ~ 14%); the back-propagation removes the libration
//! that turns delta_x into delta_theta while the encounter and the measurement last. This
//! gives `Delta I_sim` = delta_x0 of the perturbed orbit, and `Delta I_imp,meas` = delta_x0 of
//! the impulse-kicked one.
//!
//! The response compares the two, both measured the same way:
//! `R = sum Delta I_sim^2 / sum Delta I_imp,meas^2`, the factor by which the real encounters'
//! mean-square kick differs from the impulse's (what enters D_II), and the regression `slope`
//! of Delta I_sim on Delta I_imp,meas. The star's own dynamics after the kick (the bar's
//! torque, which the linearised pendulum describes to a few per cent only, its epicycle, its
//! libration) act alike on both orbits and cancel; in the impulsive limit the two orbits
//! coincide and R = slope = 1 whatever the back-propagation's accuracy. How well the
//! measurement recovers the impulse formula itself, (x x Delta v)_z / n_phi, is reported as
//! `measurement_slope` (regression of Delta I_imp,meas on it; 1.04-1.09 on the fiducial grid:
//! the linearised flow with the model's |alpha| and without d(epsilon)/dI).
//!
//! Also reported: `response_energy` = sum A_sim^2 / sum A_imp^2 with A^2 = delta_x0^2 +
//! delta_y0^2, invariant under the linearised flow (so independent of when the measurement is
//! made; for encounters lasting many libration periods delta_x0 alone depends on the phase of
//! the back-rotation, A does not), the response of a deeply trapped star's libration energy;
//! and `impulse_angle_share` = sum delta_y0^2 / sum delta_x0^2 of the impulse-kicked orbit: an
//! impulse with a radial component moves the guiding centre's azimuth (epicycle theory,
//! phi - phi_g = 2 Omega v_R/(kappa^2 R), Binney & Tremaine 2008 sec. 3.2.3), a slow-angle kick
//! the paper's D_II (which has Delta I alone) leaves out.
//!
//! Why not L_z at a fixed delay (the paper's Delta L_z at t_enc + dt): it carries the star's
//! epicyclic oscillation and, for slow encounters, the libration that turns delta_x into
//! delta_theta; neither is a change of the slow action.
//!
//! # Per cell
//!
//! With s_j = Delta I_sim and i_j = Delta I_imp,meas of sample j: slope = sum s i / sum i^2,
//! scatter = sqrt(sum (s - slope i)^2 / sum i^2), R = sum s^2 / sum i^2. Errors: ratio
//! estimators over independent samples by the delta method, e.g. sigma_R^2 =
//! var(s^2 - R i^2) / (N mean(i^2)^2) with the sample variance (N - 1): they measure the spread
//! over directions, impact azimuths and slow angles (at N = 64 a ratio estimator's error is
//! itself uncertain by ~10-30% in the heavy-tailed cells); the integration error is checked
//! separately (tolerance 1e-8 against 1e-10 moves no R by more than 0.003 sigma).
//!
//! # Streams
//!
//! Cell (M, b, u) uses `rng::star_stream(seed ^ STREAM_TAG, h)` with
//! h = splitmix64(splitmix64(splitmix64(M bits) ^ b bits) ^ u bits): a cell's draws depend only
//! on its node values, and sample j's draws only on j, so a reduced grid whose nodes are nodes
//! of the full grid redraws the first encounters of those cells; results do not depend on the
//! thread count.
//!
//! # Known biases (approximations)
//!
//! The subhalo acts at full strength only for |t - t_enc| < K tau/2: the kick misses less than
//! 1 - k/sqrt(1 + k^2) ~ 1/(2 k^2) of the straight-line kick, k = K/2 (1.25e-3 for K = 40,
//! 2.5e-3 in R); the impulse-kicked reference orbit gets the whole kick. At the smallest K,
//! 2 (encounters slower than tau > tau_lib/2: distant and slow), k = 1 and up to 29% of the
//! straight-line kick falls outside the full-strength part: those flybys are not converged in
//! the window (one, at 159 kpc and 164 km/s, reads Delta I_sim = 2.7 at K and -0.005 at K/2 in
//! the Galactic-centre frame). On the 200000 fiducial encounters of `kick-response --direct`
//! they carry 26% of the impulse D_II but 2% of the fixed-centre and 5% of the Galactic-centre
//! calibrated D, which bounds what their window costs. The star moves during the encounter: for u ~ v_* and
//! b ~ r the lever arm of the subhalo's force changes the kick at O(v b/(u r)), which is
//! physics the response measures, not a bias. The host is rigid and the subhalo on a
//! straight line at constant w.

pub use super::adiabatic_fit::{AdiabaticFit, adiabatic_fit};
pub use super::cell_statistics::{CellStatistics, cell_statistics};
use super::dop853::{Dop853, IntegrationError, StepWindow};
use super::failure::CellFailure;
use super::flyby::{Encounter, Geometry, impulse, libration, slow_angle, tidal_impulse};
pub use super::kick_table::{
    APPROXIMATIONS, CellResponse, DEFINITION, FrameResponse, KickResponse, measure_response,
};
use super::potential::{
    CentreFrame, HostGalaxy, MovingSubhalo, Potential, Sum, Switched, Taper, equations_of_motion,
};
use crate::math::geometry::{perpendicular_basis, unit_disc_point};
use crate::resonance::Resonance;
use crate::rng::{splitmix64, star_stream};
use crate::subhalo::KickFrame;
use crate::subhalo::velocity::relative_velocity_direction;
use crate::subhalo::{RelativeVelocityLaw, SubhaloProfile};
use crate::units;
use nalgebra::Vector3;
use rand::RngExt;
use serde::Serialize;
use std::f64::consts::PI;

/// Tag xor-ed into the seed for the cells' streams, so they never coincide with the Monte
/// Carlo's star streams of the same seed.
pub const STREAM_TAG: u64 = 0x6b69_636b_5f72_6573; // "kick_res"

/// Times at which the orbits' difference is read, evenly over the measurement window.
pub const MEASUREMENT_POINTS: usize = 96;

/// The measurement window's length in radial periods (module docs).
pub const MEASUREMENT_PERIODS: f64 = 3.0;

/// Everything the measurement needs (internal units).
#[derive(Clone, Debug)]
pub struct ResponseSpec {
    pub host: HostGalaxy,
    /// The co-rotation resonance of the bar in use (alpha, epsilon, n_phi).
    pub resonance: Resonance,
    /// r_res = v0/Omega_p, kpc.
    pub star_radius: f64,
    /// v_c(r_res) + dv, km/s.
    pub star_speed: f64,
    pub profile: SubhaloProfile,
    pub velocities: RelativeVelocityLaw,
    pub masses: Vec<f64>,
    pub impact_parameters: Vec<f64>,
    /// The flux-weighted CDF value of each speed.
    pub speed_quantiles: Vec<f64>,
    /// |u|, km/s.
    pub speeds: Vec<f64>,
    pub samples: usize,
    /// The largest K.
    pub crossing_times: f64,
    /// The smallest K.
    pub min_crossing_times: f64,
    /// rtol = atol of DOP853.
    pub tolerance: f64,
    pub seed: u64,
}

/// One flyby's measured and predicted slow-action change, kpc km/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Sample {
    /// delta_x0 of the perturbed orbit: the measured Delta I.
    pub delta_i_sim: f64,
    /// delta_y0 of the perturbed orbit: the action-scaled slow-angle change.
    pub delta_i_angle: f64,
    /// delta_x0 of the orbit kicked by the exact impulse at t_enc, measured the same way.
    pub delta_i_impulse_measured: f64,
    /// delta_y0 of that orbit.
    pub delta_i_angle_impulse_measured: f64,
    /// The impulse Delta I = (x x Delta v)_z / n_phi of this frame.
    pub delta_i_impulse: f64,
    /// Slow angle at t_enc, rad in [0, 2 pi) (stable point pi).
    pub slow_angle: f64,
}

fn lz(y: &[f64]) -> f64 {
    y[0] * y[4] - y[1] * y[3]
}

/// The stream of cell (M, b, u) (module docs).
pub fn cell_stream(seed: u64, mass: f64, b: f64, u: f64) -> crate::rng::Pcg64 {
    let h = splitmix64(splitmix64(splitmix64(mass.to_bits()) ^ b.to_bits()) ^ u.to_bits());
    star_stream(seed ^ STREAM_TAG, h)
}

/// One encounter's draws (module docs): u_hat in (e_R, e_phi, e_z), the unit impact direction
/// in the basis perpendicular to u_hat, the libration phase in [0, 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    pub u_hat: Vector3<f64>,
    pub impact_direction: (f64, f64),
    pub phase: f64,
}

/// One encounter's draws from `rng` at Fisher concentration `xi` (module docs: the direction,
/// then the impact azimuth, then the libration phase).
pub fn draw<R: rand::Rng + ?Sized>(rng: &mut R, xi: f64) -> Draw {
    let u_hat = relative_velocity_direction(rng, xi);
    let (cx, cy, r2) = unit_disc_point(rng);
    let rho = r2.sqrt();
    let phase = rng.random::<f64>();
    Draw {
        u_hat,
        impact_direction: (cx / rho, cy / rho),
        phase,
    }
}

impl ResponseSpec {
    pub fn integrator(&self) -> Dop853 {
        Dop853::with_tolerance(self.tolerance)
    }

    pub fn initial_state(&self) -> [f64; 6] {
        [0.0, self.star_radius, 0.0, -self.star_speed, 0.0, 0.0]
    }

    /// 2 pi / kappa at r_res, internal time.
    pub fn radial_period(&self) -> f64 {
        2.0 * PI / self.host.halo.epicyclic_frequency(self.star_radius)
    }

    /// The libration period of the unperturbed star, measured over max(8 Gyr, 4 model periods)
    /// (`flyby::libration`), or the model's 2 pi/sqrt(|alpha| epsilon) if fewer than two
    /// librations fit: (period, measured?).
    pub fn libration_period(&self) -> Result<(f64, bool), IntegrationError> {
        let model = self.resonance.libration_period();
        let span = units::from_gyr(8.0).max(4.0 * model);
        let n = 4096;
        let times: Vec<f64> = (0..=n).map(|i| span * i as f64 / n as f64).collect();
        let sol = self.integrator().integrate(
            equations_of_motion(&self.host),
            0.0,
            self.initial_state(),
            span,
            &[],
            &times,
        )?;
        let series: Vec<f64> = sol.outputs.iter().map(|y| lz(y)).collect();
        let (period, _, _) = libration(&times, &series);
        Ok(match period {
            Some(p) => (p, true),
            None => (model, false),
        })
    }

    /// The draws of cell (M, b, u): `samples` encounters from the cell's stream.
    pub fn draws(&self, mass: f64, b: f64, u: f64) -> Vec<Draw> {
        self.first_draws(mass, b, u, self.samples)
    }

    /// The first `n` draws of cell (M, b, u) (a cell refined to more samples keeps its first).
    pub fn first_draws(&self, mass: f64, b: f64, u: f64, n: usize) -> Vec<Draw> {
        let mut rng = cell_stream(self.seed, mass, b, u);
        let xi = self.velocities.concentration(u);
        (0..n).map(|_| draw(&mut rng, xi)).collect()
    }

    /// tau = sqrt(b^2 + r_s^2)/u of an encounter, internal time.
    pub fn crossing_time(&self, mass: f64, b: f64, u: f64) -> f64 {
        let r_s = self.profile.scale_radius(mass);
        (b * b + r_s * r_s).sqrt() / u
    }

    /// The K of an encounter of crossing time `tau` (module docs): tau_lib/tau clamped to
    /// [min_crossing_times, crossing_times].
    pub fn cell_crossing_times(&self, tau: f64, libration_period: f64) -> f64 {
        (libration_period / tau).clamp(self.min_crossing_times, self.crossing_times)
    }

    /// (t_enc, tau, K) of one encounter (module docs): closest approach at
    /// t_enc = U tau_lib + K tau, K the encounter's own.
    fn timing(
        &self,
        mass: f64,
        b: f64,
        u: f64,
        draw: &Draw,
        libration_period: f64,
    ) -> (f64, f64, f64) {
        let tau = self.crossing_time(mass, b, u);
        let k = self.cell_crossing_times(tau, libration_period);
        (draw.phase * libration_period + k * tau, tau, k)
    }

    /// `error`, met measuring sample `sample` of cell (M, b, u) in `frame`, with that flyby.
    pub fn cell_failure(
        &self,
        frame: KickFrame,
        (mass, b, u): (f64, f64, f64),
        sample: usize,
        draw: &Draw,
        libration_period: f64,
        error: IntegrationError,
    ) -> CellFailure {
        let (t_enc, _, _) = self.timing(mass, b, u, draw, libration_period);
        let unperturbed = self.integrator().integrate(
            equations_of_motion(&self.host),
            0.0,
            self.initial_state(),
            t_enc,
            &[],
            &[],
        );
        CellFailure {
            frame,
            mass,
            scale_radius: self.profile.scale_radius(mass),
            impact_parameter: b,
            speed: u,
            sample,
            samples: self.samples,
            encounter_time: t_enc,
            slow_angle: unperturbed
                .ok()
                .map(|sol| slow_angle(&sol.y, self.host.bar.pattern_speed(), t_enc)),
            error,
        }
    }

    /// (u_vec, b_vec) of encounter `draw` with the star at `x` (module docs): u_hat in the
    /// star's local frame (e_R, e_phi, e_z), b_vec in the basis perpendicular to it.
    fn encounter_vectors(
        &self,
        b: f64,
        u: f64,
        draw: &Draw,
        x: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let e_r = Vector3::new(x.x, x.y, 0.0).normalize();
        let e_phi = Vector3::new(-e_r.y, e_r.x, 0.0);
        let u_hat = draw.u_hat.x * e_r + draw.u_hat.y * e_phi + draw.u_hat.z * Vector3::z();
        let u_vec = u * u_hat;
        let (e1, e2) = perpendicular_basis(&u_hat);
        let b_vec = b * (e1 * draw.impact_direction.0 + e2 * draw.impact_direction.1);
        (u_vec, b_vec)
    }

    /// The exact impulse Delta v of `frame` (the star's straight-line impulse, or the tidal one)
    /// on a star at `x`, km/s.
    #[allow(clippy::too_many_arguments)]
    fn frame_impulse(
        &self,
        frame: KickFrame,
        mass: f64,
        b: f64,
        u: f64,
        x: &Vector3<f64>,
        b_vec: &Vector3<f64>,
        u_vec: &Vector3<f64>,
    ) -> Vector3<f64> {
        let encounter = Encounter {
            kind: self.profile.kind,
            mass,
            scale_radius: self.profile.scale_radius(mass),
            impact_parameter: b,
            speed: u,
            geometry: Geometry::Vertical,
        };
        match frame {
            KickFrame::FixedCentre => impulse(&encounter, b_vec, u),
            KickFrame::GalacticCentre => tidal_impulse(&encounter, x, b_vec, u_vec),
        }
    }

    /// The exact impulse's Delta I = (x x Delta v)_z / n_phi of encounter (M, b, u, draw) in
    /// `frame` on a star at `x` (what `measure` reports as `delta_i_impulse`, without orbits),
    /// kpc km/s.
    pub fn impulse_action_change(
        &self,
        frame: KickFrame,
        (mass, b, u): (f64, f64, f64),
        draw: &Draw,
        x: &Vector3<f64>,
    ) -> f64 {
        let (u_vec, b_vec) = self.encounter_vectors(b, u, draw, x);
        let dv = self.frame_impulse(frame, mass, b, u, x, &b_vec, &u_vec);
        x.cross(&dv).z / self.resonance.order.n_phi as f64
    }

    /// Fly one subhalo (M, b, u, draw) past the star in `frame` and measure (module docs).
    /// `libration_period` is the tau_lib of the back-propagation.
    pub fn measure(
        &self,
        frame: KickFrame,
        mass: f64,
        b: f64,
        u: f64,
        draw: &Draw,
        libration_period: f64,
    ) -> Result<Sample, IntegrationError> {
        self.measure_with(frame, (mass, b, u), draw, libration_period, 1.0)
    }

    /// [`measure`](Self::measure) with the subhalo acting over `fraction` K tau on either side
    /// of the same t_enc (the convergence test uses 1/2).
    pub fn measure_with(
        &self,
        frame: KickFrame,
        (mass, b, u): (f64, f64, f64),
        draw: &Draw,
        libration_period: f64,
        fraction: f64,
    ) -> Result<Sample, IntegrationError> {
        let r_s = self.profile.scale_radius(mass);
        let (t_enc, tau, k) = self.timing(mass, b, u, draw, libration_period);
        let span = fraction * k * tau;
        let t_start = t_enc - span;
        let t_read = t_enc + span;
        let p_r = self.radial_period();
        let window_length = MEASUREMENT_PERIODS * p_r;
        let t_end = t_read + window_length;
        let y0 = self.initial_state();
        let unperturbed = self.integrator().integrate(
            equations_of_motion(&self.host),
            0.0,
            y0,
            t_enc,
            &[],
            &[t_start],
        )?;
        let (y_start, y_enc) = (unperturbed.outputs[0], unperturbed.y);
        let x = Vector3::new(y_enc[0], y_enc[1], y_enc[2]);
        let v = Vector3::new(y_enc[3], y_enc[4], y_enc[5]);
        let (u_vec, b_vec) = self.encounter_vectors(b, u, draw, &x);
        let subhalo = MovingSubhalo {
            kind: self.profile.kind,
            mass,
            scale_radius: r_s,
            position_at_encounter: x + b_vec,
            velocity: u_vec + v,
            encounter_time: t_enc,
        };
        let dv = self.frame_impulse(frame, mass, b, u, &x, &b_vec, &u_vec);
        let n_phi = self.resonance.order.n_phi as f64;
        let delta_i_impulse = x.cross(&dv).z / n_phi;

        // The subhalo acts on [t_enc - K tau, t_enc + K tau], tapered over the outer halves
        // (symmetric, so the parallel force's impulse cancels as on the infinite line); the step
        // is capped at tau/10 there and the integration split at the switch-off.
        let window = StepWindow {
            start: t_start,
            end: t_read,
            max_step: 0.1 * tau,
        };
        let subhalo = Switched {
            inner: subhalo,
            centre: t_enc,
            full: 0.5 * span,
            zero: span,
            taper: Taper::CosSquared,
        };
        let outputs: Vec<f64> = (0..MEASUREMENT_POINTS)
            .map(|i| t_read + window_length * (i as f64 + 0.5) / MEASUREMENT_POINTS as f64)
            .collect();
        let host = &self.host;
        // [perturbed, unperturbed, impulse-kicked] orbits in one system
        let joint = |perturbed: &dyn Potential| {
            let f = |t: f64, y: &[f64; 18]| -> [f64; 18] {
                let ap = perturbed.acceleration(&Vector3::new(y[0], y[1], y[2]), t);
                let au = host.acceleration(&Vector3::new(y[6], y[7], y[8]), t);
                let ai = host.acceleration(&Vector3::new(y[12], y[13], y[14]), t);
                [
                    y[3], y[4], y[5], ap.x, ap.y, ap.z, y[9], y[10], y[11], au.x, au.y, au.z,
                    y[15], y[16], y[17], ai.x, ai.y, ai.z,
                ]
            };
            let mut y18 = [0.0; 18];
            for c in 0..3 {
                y18[6 * c..6 * c + 6].copy_from_slice(&y_start);
            }
            let before = self
                .integrator()
                .integrate(f, t_start, y18, t_enc, &[window], &[])?;
            let mut y = before.y;
            y[15] += dv.x;
            y[16] += dv.y;
            y[17] += dv.z;
            self.integrator()
                .integrate(f, t_enc, y, t_end, &[window], &outputs)
        };
        let sol = match frame {
            KickFrame::FixedCentre => joint(&Sum(host.clone(), subhalo))?,
            KickFrame::GalacticCentre => joint(&Sum(host.clone(), CentreFrame(subhalo)))?,
        };
        let omega = 2.0 * PI / libration_period;
        let scale = omega / self.resonance.alpha.abs();
        // the Hann-weighted mean of the back-propagated (delta_x, delta_y) of orbit `c` against
        // the unperturbed one
        let measured = |c: usize| {
            let (mut x0, mut y0, mut weights) = (0.0, 0.0, 0.0);
            for (i, (y, &t)) in sol.outputs.iter().zip(&outputs).enumerate() {
                let hann = (PI * (i as f64 + 0.5) / MEASUREMENT_POINTS as f64)
                    .sin()
                    .powi(2);
                weights += hann;
                let (a, u0) = (&y[6 * c..6 * c + 6], &y[6..12]);
                let dx = (lz(a) - lz(u0)) / n_phi;
                let dphi = (a[1].atan2(a[0]) - u0[1].atan2(u0[0]) + PI).rem_euclid(2.0 * PI) - PI;
                let dy = scale * n_phi * dphi;
                let (s, co) = (omega * (t - t_enc)).sin_cos();
                x0 += hann * (dx * co - dy * s);
                y0 += hann * (dx * s + dy * co);
            }
            (x0 / weights, y0 / weights)
        };
        let (delta_i_sim, delta_i_angle) = measured(0);
        let (delta_i_impulse_measured, delta_i_angle_impulse_measured) = measured(2);
        Ok(Sample {
            delta_i_sim,
            delta_i_angle,
            delta_i_impulse_measured,
            delta_i_angle_impulse_measured,
            delta_i_impulse,
            slow_angle: slow_angle(&y_enc, self.host.bar.pattern_speed(), t_enc),
        })
    }
}

/// The share of the impulse D_II's speed weight lambda(xi(u)) f(u)/u below |u| (the fixed-centre
/// D_II's b integral does not depend on u, so this is the share of D_II from slower encounters).
pub fn impulse_speed_cdf(law: &RelativeVelocityLaw, u: f64) -> f64 {
    (1.0 - law.velocity_integral_above(u) / law.velocity_integral()).clamp(0.0, 1.0)
}

/// |u| at which [`impulse_speed_cdf`] is `p` (bisection), km/s.
pub fn impulse_speed_quantile(law: &RelativeVelocityLaw, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, law.speed_cut());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if impulse_speed_cdf(law, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-10 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The share of the impulse D_II below the lowest speed node, and above the highest.
pub const SPEED_NODE_SHARES: (f64, f64) = (0.008, 0.03);

/// The speed nodes of an `n`-speed grid: log-spaced from the speed with
/// [`SPEED_NODE_SHARES`].0 of the impulse D_II below it to the one with .1 above it (one node:
/// the median), and the share of D_II below each: (speeds km/s, shares).
pub fn speed_nodes(law: &RelativeVelocityLaw, n: usize) -> (Vec<f64>, Vec<f64>) {
    let speeds: Vec<f64> = if n == 1 {
        vec![impulse_speed_quantile(law, 0.5)]
    } else {
        let lo = impulse_speed_quantile(law, SPEED_NODE_SHARES.0).ln();
        let hi = impulse_speed_quantile(law, 1.0 - SPEED_NODE_SHARES.1).ln();
        (0..n)
            .map(|k| (lo + (hi - lo) * k as f64 / (n - 1) as f64).exp())
            .collect()
    };
    let shares = speeds.iter().map(|&u| impulse_speed_cdf(law, u)).collect();
    (speeds, shares)
}
