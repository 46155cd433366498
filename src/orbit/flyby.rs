//! One star and one subhalo, as in the paper's test-particle simulations (`sec:simulations`,
//! docs/design.md 2.6).
//!
//! The star starts at x = (0, r_res, 0) with v = (-(v_c(r_res) + dv), 0, 0), r_res = v0/Omega_p
//! (the flat-curve co-rotation radius) and v_c the halo's alone, whatever the bar, so every bar
//! starts the same star. At t = 0 the bar's major axis lies along x and the bar turns in the
//! star's (positive) sense. Orbits are integrated in the inertial frame with the Galactic centre
//! fixed.
//!
//! Slow angle: phi_slow = 2 (phi_star - Omega_p t), reduced to [0, 2 pi). With the bar's
//! potential minimum on its major axis (phi_slow = 0), the co-rotation pendulum's stable point
//! is phi_slow = pi (the minor axis, where the paper's H = alpha x^2/2 - epsilon cos phi with
//! alpha < 0 puts it, docs/design.md 2.2); the star starts there.
//!
//! The subhalo moves with velocity w in the Galactic frame (vertical: w = |w| e_z; in-plane:
//! w parallel to the star's velocity at t_enc), placed so that its separation from the star's
//! linearly extrapolated position is b_vec + u (t - t_enc), u = w - v_star; b_vec is b e_phi
//! projected perpendicular to u and rescaled to length b (as the authors' code does).
//!
//! Frames ([`KickFrame`], `[flyby] frame`): `FixedCentre`, spelt `inertial` (the paper: the Galactic centre held fixed,
//! the star feels host + subhalo) or `GalacticCentre` (the rigid Galaxy falls freely towards the
//! subhalo: the star feels host + a_sub(x) - a_sub(0), the frame in which the `tidal` kick of
//! the Monte Carlo is defined; docs/design.md 2.7). In both the subhalo moves on the same straight
//! line with velocity w relative to the centre, and the orbits start from the same state, so the
//! two differ only by the centre's acceleration. The impulse each is compared with is its own:
//! the star's straight-line impulse (inertial) or that impulse minus the centre's from the same
//! line in the rigid-pair limit of `montecarlo::encounter` (both see the relative velocity u).

use super::dop853::{Dop853, IntegrationError, StepWindow};
use super::failure::EncounterFailure;
use super::potential::{
    CentreFrame, HostGalaxy, MovingSubhalo, Potential, Sum, equations_of_motion,
};
use crate::resonance::Resonance;
use crate::subhalo::{KickFrame, ProfileKind};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// L_z samples over the unperturbed run from which [`libration`] measures the period and the
/// amplitude (`FlybySetup::unperturbed`). Crossings are interpolated linearly between samples,
/// so the period's error falls as the square of the spacing: 4096 samples over the fiducial
/// 8 Gyr are one per ~2 Myr, ~450 per libration (0.89 Gyr). Measured over 4 Gyr (test
/// `flyby_settings_are_converged`): twice the samples move the period by 2.6e-7 relative, an
/// eighth of them by 1.4e-5 (64 times more: second order, as it should be).
pub const LIBRATION_SAMPLES: usize = 4096;

/// The relative accuracy of the measured libration period that [`LIBRATION_SAMPLES`] gives
/// (measured 2.6e-7, see above).
pub const LIBRATION_PERIOD_ACCURACY: f64 = 1e-6;

/// Where the adaptive step is capped around closest approach (a [`StepWindow`]): within
/// `crossings` crossing times t_cross = sqrt(b^2 + r_s^2)/|u| either side of t_enc, at most
/// `step_fraction` t_cross per step, so a fast, close passage is never stepped over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncounterWindow {
    pub crossings: f64,
    pub step_fraction: f64,
}

impl EncounterWindow {
    /// +-30 crossing times at <= t_cross/10 per step. The force of a Plummer or Hernquist
    /// subhalo 30 t_cross away is below 1/900 of its peak and varies on the scale of the time
    /// itself, which the unconstrained error control follows; inside, ten steps per crossing
    /// resolve the pulse. Doubling the window and halving the cap change Delta L_z by at most
    /// 2.0e-9 of the impulse's kick at the default tolerance 1e-12 (measured for b = 0.3 kpc,
    /// |w| = 100 km/s and b = 1 kpc, |w| = 600 km/s, M = 1e8 M_sun, two slow angles, three
    /// delays; test `flyby_settings_are_converged`), below [`ENCOUNTER_WINDOW_ACCURACY`].
    pub const STANDARD: Self = Self {
        crossings: 30.0,
        step_fraction: 0.1,
    };
}

/// The change of Delta L_z, as a fraction of the impulse's kick, that halving
/// [`EncounterWindow::STANDARD`]'s step cap and doubling its width may cause (measured 2.0e-9).
pub const ENCOUNTER_WINDOW_ACCURACY: f64 = 1e-8;

/// Floors of the crossing time's length (kpc) and speed (km/s): a point mass through the star
/// (b = r_s = 0) still gets a finite window, and a subhalo co-moving with the star (u = 0) a
/// finite one rather than an infinite or NaN time.
const CROSSING_LENGTH_FLOOR: f64 = 1e-3;
const CROSSING_SPEED_FLOOR: f64 = 1e-6;

/// Below this fraction of b, the projection of b e_phi perpendicular to u counts as zero (e_phi
/// parallel to u) and e_R is projected instead: well above rounding (1e-16), far below any
/// geometry a grid asks for.
const PARALLEL_PROJECTION: f64 = 1e-12;

/// Direction of the subhalo's Galactic-frame velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    /// w = |w| e_z.
    Vertical,
    /// w parallel to the star's velocity at t_enc.
    InPlane,
}

/// The star and its host: everything shared by all encounters.
#[derive(Clone, Debug, PartialEq)]
pub struct FlybySetup {
    pub host: HostGalaxy,
    /// The resonance of the bar in use (its epsilon, half-width and libration period).
    pub resonance: Resonance,
    /// r_res = v0/Omega_p, kpc.
    pub star_radius: f64,
    /// v_c(r_res) + dv, km/s.
    pub star_speed: f64,
    /// Integration span, internal time.
    pub duration: f64,
    /// rtol = atol of DOP853.
    pub tolerance: f64,
    /// Inertial (Galactic centre fixed) or Galactic-centre frame.
    pub frame: KickFrame,
}

/// One subhalo of the grid: mass M_sun, r_s kpc, b kpc, |w| km/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encounter {
    pub kind: ProfileKind,
    pub mass: f64,
    pub scale_radius: f64,
    pub impact_parameter: f64,
    pub speed: f64,
    pub geometry: Geometry,
}

/// The unperturbed orbit: its libration and the states at the encounter times and delays.
#[derive(Clone, Debug, PartialEq)]
pub struct UnperturbedOrbit {
    /// Libration period of L_z measured on the orbit (None if fewer than two cycles), internal time.
    pub libration_period: Option<f64>,
    /// Half the peak-to-peak range of L_z over the run, kpc km/s.
    pub libration_amplitude: f64,
    /// Mean L_z, kpc km/s.
    pub mean_lz: f64,
    /// Relative Jacobi drift |E_J(end) - E_J(0)| / |E_J(0)|.
    pub jacobi_error: f64,
    pub encounter_times: Vec<f64>,
    /// State (x, v) at each encounter time.
    pub encounter_states: Vec<[f64; 6]>,
    /// L_z at t_enc + delay, [encounter][delay].
    pub lz_after: Vec<Vec<f64>>,
    pub delays: Vec<f64>,
}

/// The result of one encounter at one slow angle.
#[derive(Clone, Debug, PartialEq)]
pub struct FlybyOutcome {
    pub encounter_time: f64,
    /// |u| = |w - v_star| at t_enc, km/s.
    pub relative_speed: f64,
    /// phi_slow at t_enc in [0, 2 pi) (stable point pi).
    pub slow_angle: f64,
    /// L_z(perturbed) - L_z(unperturbed) at t_enc + delay, kpc km/s, one per delay.
    pub delta_lz_sim: Vec<f64>,
    /// (x_star x Delta v)_z with the straight-line impulse, kpc km/s.
    pub delta_lz_impulse: f64,
    /// Host-only Jacobi integral of the perturbed orbit at t = 0 and at its end, (km/s)^2.
    pub jacobi_before: f64,
    pub jacobi_after: f64,
    pub evaluations: usize,
}

fn lz(y: &[f64; 6]) -> f64 {
    y[0] * y[4] - y[1] * y[3]
}

/// Slow angle 2 (phi - Omega_p t) in [0, 2 pi).
pub fn slow_angle(y: &[f64; 6], pattern_speed: f64, t: f64) -> f64 {
    (2.0 * (y[1].atan2(y[0]) - pattern_speed * t)).rem_euclid(2.0 * PI)
}

impl FlybySetup {
    /// The initial state (x, v) of docs/design.md 2.6.
    pub fn initial_state(&self) -> [f64; 6] {
        [0.0, self.star_radius, 0.0, -self.star_speed, 0.0, 0.0]
    }

    fn integrator(&self) -> Dop853 {
        Dop853::with_tolerance(self.tolerance)
    }

    fn jacobi(&self, y: &[f64; 6], t: f64) -> f64 {
        self.host.jacobi(
            &Vector3::new(y[0], y[1], y[2]),
            &Vector3::new(y[3], y[4], y[5]),
            t,
        )
    }

    /// Integrate the unperturbed orbit, measure its libration, and place `slow_angles` encounter
    /// times t_enc + k tau / N (k < N) over one libration period tau (the measured one, or the
    /// resonance's tau_lib if the run holds fewer than two cycles).
    pub fn unperturbed(
        &self,
        encounter_time: f64,
        slow_angles: usize,
        delays: &[f64],
    ) -> Result<UnperturbedOrbit, IntegrationError> {
        self.unperturbed_sampled(encounter_time, slow_angles, delays, LIBRATION_SAMPLES)
    }

    /// [`Self::unperturbed`] with `samples` L_z samples for the libration (convergence checks).
    pub fn unperturbed_sampled(
        &self,
        encounter_time: f64,
        slow_angles: usize,
        delays: &[f64],
        samples: usize,
    ) -> Result<UnperturbedOrbit, IntegrationError> {
        let times: Vec<f64> = (0..=samples)
            .map(|i| self.duration * i as f64 / samples as f64)
            .collect();
        let y0 = self.initial_state();
        let sol = self.integrator().integrate(
            equations_of_motion(&self.host),
            0.0,
            y0,
            self.duration,
            &[],
            &times,
        )?;
        let series: Vec<f64> = sol.outputs.iter().map(lz).collect();
        let (period, amplitude, mean) = libration(&times, &series);
        let tau = period.unwrap_or_else(|| self.resonance.libration_period());
        let encounter_times: Vec<f64> = (0..slow_angles.max(1))
            .map(|k| encounter_time + tau * k as f64 / slow_angles.max(1) as f64)
            .collect();
        let mut wanted = encounter_times.clone();
        for &t in &encounter_times {
            wanted.extend(delays.iter().map(|d| t + d));
        }
        let sol2 = self.integrator().integrate(
            equations_of_motion(&self.host),
            0.0,
            y0,
            self.duration,
            &[],
            &wanted,
        )?;
        let n = encounter_times.len();
        let encounter_states = sol2.outputs[..n].to_vec();
        let lz_after = (0..n)
            .map(|k| {
                (0..delays.len())
                    .map(|d| lz(&sol2.outputs[n + k * delays.len() + d]))
                    .collect()
            })
            .collect();
        let jacobi_error = ((self.jacobi(&sol.y, self.duration) - self.jacobi(&y0, 0.0))
            / self.jacobi(&y0, 0.0))
        .abs();
        Ok(UnperturbedOrbit {
            libration_period: period,
            libration_amplitude: amplitude,
            mean_lz: mean,
            jacobi_error,
            encounter_times,
            encounter_states,
            lz_after,
            delays: delays.to_vec(),
        })
    }

    /// The subhalo for `encounter` at the star's state `y` at time `t_enc`, with b_vec and u.
    pub fn place_subhalo(
        &self,
        encounter: &Encounter,
        y: &[f64; 6],
        t_enc: f64,
    ) -> (MovingSubhalo, Vector3<f64>, Vector3<f64>) {
        let x = Vector3::new(y[0], y[1], y[2]);
        let v = Vector3::new(y[3], y[4], y[5]);
        let w = match encounter.geometry {
            Geometry::Vertical => Vector3::new(0.0, 0.0, encounter.speed),
            Geometry::InPlane => encounter.speed * v.normalize(),
        };
        let u = w - v;
        // A subhalo co-moving with the star (u = 0) has no closest approach; keep b_vec in the
        // plane then (its impulse prediction is infinite and says so).
        let u_hat = if u.norm() > 0.0 {
            u.normalize()
        } else {
            Vector3::z()
        };
        let phi = y[1].atan2(y[0]);
        let e_phi = Vector3::new(-phi.sin(), phi.cos(), 0.0);
        let b0 = encounter.impact_parameter * e_phi;
        let mut b_vec = b0 - b0.dot(&u_hat) * u_hat;
        let norm = b_vec.norm();
        if norm > PARALLEL_PROJECTION * encounter.impact_parameter {
            b_vec *= encounter.impact_parameter / norm;
        } else {
            // e_phi parallel to u: fall back to e_R projected perpendicular to u.
            let e_r = Vector3::new(phi.cos(), phi.sin(), 0.0);
            let alt = e_r - e_r.dot(&u_hat) * u_hat;
            b_vec = encounter.impact_parameter * alt.normalize();
        }
        let subhalo = MovingSubhalo {
            kind: encounter.kind,
            mass: encounter.mass,
            scale_radius: encounter.scale_radius,
            position_at_encounter: x + b_vec,
            velocity: w,
            encounter_time: t_enc,
        };
        (subhalo, b_vec, u)
    }

    /// `error`, met integrating `encounter` at slow angle `k` of `orbit`, with that encounter.
    pub fn encounter_failure(
        &self,
        encounter: &Encounter,
        orbit: &UnperturbedOrbit,
        k: usize,
        error: IntegrationError,
    ) -> EncounterFailure {
        let t_enc = orbit.encounter_times[k];
        EncounterFailure {
            encounter: *encounter,
            slow_angle: slow_angle(
                &orbit.encounter_states[k],
                self.host.bar.pattern_speed(),
                t_enc,
            ),
            encounter_time: t_enc,
            error,
        }
    }

    /// Integrate the perturbed orbit of the encounter at slow angle `k` of `orbit` from t = 0 to
    /// `t_end`, and compare L_z with the unperturbed orbit at t_enc + each delay.
    pub fn perturbed(
        &self,
        encounter: &Encounter,
        orbit: &UnperturbedOrbit,
        k: usize,
        t_end: f64,
    ) -> Result<FlybyOutcome, IntegrationError> {
        self.perturbed_in_window(encounter, orbit, k, t_end, &EncounterWindow::STANDARD)
    }

    /// [`Self::perturbed`] with another step window about closest approach (convergence checks).
    pub fn perturbed_in_window(
        &self,
        encounter: &Encounter,
        orbit: &UnperturbedOrbit,
        k: usize,
        t_end: f64,
        encounter_window: &EncounterWindow,
    ) -> Result<FlybyOutcome, IntegrationError> {
        let t_enc = orbit.encounter_times[k];
        let y_enc = orbit.encounter_states[k];
        let (subhalo, b_vec, u) = self.place_subhalo(encounter, &y_enc, t_enc);
        let u_norm = u.norm();
        // The encounter lasts ~ sqrt(b^2 + r_s^2)/u (`EncounterWindow`).
        let crossing = (encounter.impact_parameter.powi(2) + encounter.scale_radius.powi(2))
            .sqrt()
            .max(CROSSING_LENGTH_FLOOR)
            / u_norm.max(CROSSING_SPEED_FLOOR);
        let reach = encounter_window.crossings * crossing;
        let window = StepWindow {
            start: (t_enc - reach).max(0.0),
            end: (t_enc + reach).min(t_end),
            max_step: encounter_window.step_fraction * crossing,
        };
        let outputs: Vec<f64> = orbit.delays.iter().map(|d| t_enc + d).collect();
        let y0 = self.initial_state();
        let integrate = |potential: &dyn Potential| {
            self.integrator().integrate(
                equations_of_motion(potential),
                0.0,
                y0,
                t_end,
                &[window],
                &outputs,
            )
        };
        let sol = match self.frame {
            KickFrame::FixedCentre => integrate(&Sum(self.host.clone(), subhalo))?,
            KickFrame::GalacticCentre => integrate(&Sum(self.host.clone(), CentreFrame(subhalo)))?,
        };
        let delta_lz_sim = sol
            .outputs
            .iter()
            .zip(&orbit.lz_after[k])
            .map(|(y, l0)| lz(y) - l0)
            .collect();
        let x = Vector3::new(y_enc[0], y_enc[1], y_enc[2]);
        let dv = match self.frame {
            KickFrame::FixedCentre => impulse(encounter, &b_vec, u_norm),
            KickFrame::GalacticCentre => tidal_impulse(encounter, &x, &b_vec, &u),
        };
        Ok(FlybyOutcome {
            encounter_time: t_enc,
            relative_speed: u_norm,
            slow_angle: slow_angle(&y_enc, self.host.bar.pattern_speed(), t_enc),
            delta_lz_sim,
            delta_lz_impulse: x.cross(&dv).z,
            jacobi_before: self.jacobi(&y0, 0.0),
            jacobi_after: self.jacobi(&sol.y, t_end),
            evaluations: sol.evaluations,
        })
    }
}

/// Straight-line impulse Delta v = (2GM/u) h(b) b_hat (paper eq. after `eq:force_plummer`),
/// km/s: the profile's own impulse ([`ProfileKind::impulse`], the one the Monte Carlo and the
/// analytic model use) with the encounter's mass and r_s.
pub fn impulse(encounter: &Encounter, b_vec: &Vector3<f64>, u: f64) -> Vector3<f64> {
    encounter
        .kind
        .impulse(encounter.mass, encounter.scale_radius, b_vec, u)
}

/// The star's straight-line impulse minus the Galactic centre's (at the origin) from the same
/// line, both seeing the relative velocity `u` (the rigid-pair tidal kick of
/// `montecarlo::encounter`, docs/design.md 2.4), km/s: [`ProfileKind::tidal_impulse`] with the
/// encounter's mass and r_s.
pub fn tidal_impulse(
    encounter: &Encounter,
    x: &Vector3<f64>,
    b_vec: &Vector3<f64>,
    u: &Vector3<f64>,
) -> Vector3<f64> {
    encounter
        .kind
        .tidal_impulse(encounter.mass, encounter.scale_radius, x, b_vec, u)
}

/// Libration of a sampled L_z(t): (period, half peak-to-peak, mean). Crossings are detected
/// with hysteresis (upward through mean + amplitude/2, then downward through mean - amplitude/2,
/// alternately) so epicyclic wiggles on the libration are not counted; with n >= 3 alternating
/// crossings (n odd after dropping the last if needed) the period is 2 (t_last - t_first)/(n - 1).
/// None if the run holds less than one full libration.
pub fn libration(times: &[f64], series: &[f64]) -> (Option<f64>, f64, f64) {
    let mean = series.iter().sum::<f64>() / series.len() as f64;
    let (lo, hi) = series
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let amplitude = 0.5 * (hi - lo);
    let (up, down) = (mean + 0.5 * amplitude, mean - 0.5 * amplitude);
    let mut crossings = Vec::new();
    let mut looking_up = series[0] < up;
    for i in 1..series.len() {
        let (level, crossed) = if looking_up {
            (up, series[i - 1] < up && series[i] >= up)
        } else {
            (down, series[i - 1] > down && series[i] <= down)
        };
        if crossed {
            let f = (level - series[i - 1]) / (series[i] - series[i - 1]);
            crossings.push(times[i - 1] + f * (times[i] - times[i - 1]));
            looking_up = !looking_up;
        }
    }
    if crossings.len() % 2 == 0 && !crossings.is_empty() {
        crossings.pop();
    }
    let period = (crossings.len() >= 3).then(|| {
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
    });
    (period, amplitude, mean)
}

/// r2_score as in scikit-learn: 1 - sum (y - f)^2 / sum (y - mean y)^2, with y the simulated
/// ("true") values and f the predictions. NaN if fewer than two values; if y is constant, 1 for
/// a perfect prediction and 0 otherwise (sklearn's convention).
pub fn r2_score(truth: &[f64], prediction: &[f64]) -> f64 {
    if truth.len() < 2 {
        return f64::NAN;
    }
    let mean = truth.iter().sum::<f64>() / truth.len() as f64;
    let ss_res: f64 = truth
        .iter()
        .zip(prediction)
        .map(|(y, f)| (y - f).powi(2))
        .sum();
    let ss_tot: f64 = truth.iter().map(|y| (y - mean).powi(2)).sum();
    if ss_tot == 0.0 {
        return if ss_res == 0.0 { 1.0 } else { 0.0 };
    }
    1.0 - ss_res / ss_tot
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r2_score_matches_sklearn_conventions() {
        let y = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(r2_score(&y, &y), 1.0);
        // Predicting the mean gives 0; sklearn's doc example gives 0.948...
        assert!(r2_score(&y, &[2.5; 4]).abs() < 1e-15);
        let r = r2_score(&[3.0, -0.5, 2.0, 7.0], &[2.5, 0.0, 2.0, 8.0]);
        assert!((r - 0.948_608_137_044_967_8).abs() < 1e-12, "{r}");
    }

    /// The star of docs/design.md 2.6 in the fiducial halo and analytic bar, at the default
    /// tolerance (1e-12), over `gyr`.
    fn fiducial_setup(gyr: f64) -> FlybySetup {
        use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
        use crate::orbit::AnalyticBar3d;
        use crate::orbit::potential::Bar3d;
        use crate::resonance::ResonanceOrder;
        let halo = CoredLogHalo::new(230.0, 0.1);
        let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
        let r = 230.0 / 35.0;
        let star_speed = halo.circular_velocity(r) + 10.0;
        FlybySetup {
            resonance: Resonance::new(ResonanceOrder::COROTATION, &halo, &bar).unwrap(),
            host: HostGalaxy {
                halo,
                bar: Bar3d::Analytic(AnalyticBar3d::new(bar, None)),
            },
            star_radius: r,
            star_speed,
            duration: crate::units::from_gyr(gyr),
            tolerance: 1e-12,
            frame: KickFrame::FixedCentre,
        }
    }

    #[test]
    fn flyby_settings_are_converged() {
        // The sampling of the libration: twice the samples, the same period to
        // LIBRATION_PERIOD_ACCURACY (linear interpolation of the crossings: error ~ spacing^2).
        let setup = fiducial_setup(4.0);
        let t_enc = crate::units::from_gyr(1.0);
        let delays: Vec<f64> = [0.0, 0.05, 0.3].map(crate::units::from_gyr).to_vec();
        let orbit = setup.unperturbed(t_enc, 2, &delays).unwrap();
        let fine = setup
            .unperturbed_sampled(t_enc, 2, &delays, 2 * LIBRATION_SAMPLES)
            .unwrap();
        let (p, q) = (
            orbit.libration_period.unwrap(),
            fine.libration_period.unwrap(),
        );
        eprintln!("libration period {p} vs {q}: {:e}", (p / q - 1.0).abs());
        assert!(
            (p / q - 1.0).abs() < LIBRATION_PERIOD_ACCURACY,
            "{p} vs {q}"
        );
        // Control: an eighth of the samples is more than ten times worse (second order: 64
        // times), so the comparison resolves the sampling error rather than noise.
        let coarse = setup
            .unperturbed_sampled(t_enc, 2, &delays, LIBRATION_SAMPLES / 8)
            .unwrap();
        let c = coarse.libration_period.unwrap();
        eprintln!("coarse period {c}: {:e}", (c / q - 1.0).abs());
        assert!((c / q - 1.0).abs() > 10.0 * (p / q - 1.0).abs());

        // The step window: twice as wide and half the step cap, the same Delta L_z to
        // ENCOUNTER_WINDOW_ACCURACY of the kick, for a close, slow passage and a fast one.
        let wider = EncounterWindow {
            crossings: 2.0 * EncounterWindow::STANDARD.crossings,
            step_fraction: 0.5 * EncounterWindow::STANDARD.step_fraction,
        };
        for (b, speed) in [(0.3, 100.0), (1.0, 600.0)] {
            let encounter = Encounter {
                kind: ProfileKind::Plummer,
                mass: 1e8,
                scale_radius: 1.62,
                impact_parameter: b,
                speed,
                geometry: Geometry::Vertical,
            };
            for k in 0..2 {
                let a = setup
                    .perturbed(&encounter, &orbit, k, setup.duration)
                    .unwrap();
                let w = setup
                    .perturbed_in_window(&encounter, &orbit, k, setup.duration, &wider)
                    .unwrap();
                let scale = a.delta_lz_impulse.abs();
                for (x, y) in a.delta_lz_sim.iter().zip(&w.delta_lz_sim) {
                    eprintln!(
                        "b {b} u {speed} k {k}: {x} vs {y}: {:e}",
                        (x - y).abs() / scale
                    );
                    assert!(
                        (x - y).abs() < ENCOUNTER_WINDOW_ACCURACY * scale,
                        "b = {b}, |w| = {speed}, k = {k}: {x} vs {y} (kick {scale})"
                    );
                }
            }
        }
    }

    #[test]
    fn libration_of_a_sampled_sine_is_its_period_and_amplitude() {
        let times: Vec<f64> = (0..2000).map(|i| i as f64 * 0.01).collect();
        let series: Vec<f64> = times
            .iter()
            .map(|t| 5.0 + 2.0 * (2.0 * PI * t / 3.1).sin() + 0.05 * (2.0 * PI * t / 0.1).sin())
            .collect();
        let (p, a, _) = libration(&times, &series);
        assert!((p.unwrap() - 3.1).abs() < 0.01, "{p:?}");
        assert!((a - 2.0).abs() < 0.06, "{a}");
    }
}
