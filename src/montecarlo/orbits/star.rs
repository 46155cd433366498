//! One star of the orbit ensemble: its initial phase-space state, its sampled encounters, and
//! its orbit through them (the module docs of `montecarlo::orbits` state the design).

use super::OrbitEnsembleSpec;
use crate::math::geometry::{perpendicular_basis, unit_disc_point};
use crate::montecarlo::encounter::ExactSampler;
use crate::montecarlo::star::{Mode, StarDynamics, StarState};
use crate::orbit::dop853::{Dop853, IntegrationError, StepWindow};
use crate::orbit::potential::{CentreFrame, HostGalaxy, MovingSubhalo, Potential, Switched, Taper};
use crate::subhalo::KickFrame;
use crate::subhalo::samplers::{FluxSpeedSampler, MassSampler};
use crate::subhalo::velocity::relative_velocity_direction;
use nalgebra::Vector3;
use rand_distr::{Distribution, Exp1};
use std::cell::RefCell;
use std::f64::consts::PI;

/// The step cap about each closest approach: within `STEP_WINDOW_CROSSINGS` crossing times
/// tau = sqrt(b^2 + r_s^2)/u of t_enc, at most tau / `STEPS_PER_CROSSING` per step, so that
/// the error control never steps over a short pulse (its first trial step after a quiet stretch
/// can be far longer than tau); outside, the pulse's force has fallen below
/// (1 + 9)^(-3/2) = 3% of its peak and the error control follows it. The cap is set only where
/// it can bind, tau / STEPS_PER_CROSSING below the natural step (about a twentieth of the
/// orbital period at co-rotation): a cap on every encounter's window would triple the steps.
pub const STEP_WINDOW_CROSSINGS: f64 = 3.0;

/// See [`STEP_WINDOW_CROSSINGS`].
pub const STEPS_PER_CROSSING: f64 = 3.0;

/// Subhaloes are placed at multiples of this (internal time, 20 Myr): a ninth of the orbital
/// period at co-rotation, so the aim's lead time grows by at most that, and the integration
/// stops once per interval rather than once per encounter.
pub fn placement_interval() -> f64 {
    crate::units::from_gyr(0.02)
}

/// One sampled encounter before it is placed: what the star's stream drew (internal units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedEncounter {
    pub mass: f64,
    pub scale_radius: f64,
    /// |u|, km/s.
    pub speed: f64,
    /// u_hat in the local frame (e_R, e_phi, e_z) of the star's predicted position at t_enc.
    pub direction: Vector3<f64>,
    /// b_vec in that frame, kpc: b_max (p_x e1 + p_y e2), (e1, e2) = perpendicular_basis(u_hat).
    pub impact_vector: Vector3<f64>,
    /// t_enc, internal time.
    pub encounter_time: f64,
    /// The subhalo acts over t_enc +- this (full strength over the inner half).
    pub half_window: f64,
}

impl PlannedEncounter {
    /// tau = sqrt(b^2 + r_s^2)/u, internal time.
    pub fn crossing_time(&self) -> f64 {
        (self.impact_vector.norm_squared() + self.scale_radius * self.scale_radius).sqrt()
            / self.speed
    }
}

/// The star's sampled encounters with t_enc in (0, duration], in time order, each drawn from
/// `rng` as the module docs list (mass, speed, direction, impact point, then the next waiting
/// time), starting from the first closest approach `first` (drawn by `StarState::new`).
pub fn plan_encounters(
    spec: &OrbitEnsembleSpec,
    rng: &mut crate::rng::Pcg64,
    first: f64,
) -> Vec<PlannedEncounter> {
    let pop = &spec.population;
    let rate = pop.encounter_rate(spec.resonance.radius);
    let masses = MassSampler::new(&pop.mass_function);
    let speeds = FluxSpeedSampler::new(pop.velocities.star_speed, pop.velocities.sigma);
    let b_max = pop.max_impact_parameter;
    let mut planned = Vec::new();
    let mut t = first;
    while t <= spec.duration {
        let mass = masses.sample_by_exponential(rng);
        let speed = speeds.sample(rng);
        let direction = relative_velocity_direction(rng, pop.velocities.concentration(speed));
        let (e1, e2) = perpendicular_basis(&direction);
        let (px, py, _) = unit_disc_point(rng);
        let impact_vector = b_max * (e1 * px + e2 * py);
        let scale_radius = pop.profile.scale_radius(mass);
        let mut e = PlannedEncounter {
            mass,
            scale_radius,
            speed,
            direction,
            impact_vector,
            encounter_time: t,
            half_window: 0.0,
        };
        // 2 K tau, shortened symmetrically so that the window opens at t >= -lead_in (the
        // orbit before t = 0 is integrated backwards from the initial state, `integrate_in`)
        e.half_window = (2.0 * spec.crossing_times * e.crossing_time()).min(t + spec.lead_in);
        planned.push(e);
        let gap: f64 = Exp1.sample(rng);
        t += gap / rate;
    }
    planned
}

/// The phase-space state (x, v) of pendulum point (theta, x): slow angle theta + pi, so azimuth
/// phi = (theta + pi)/2 at t = 0 (the bar's major axis on the x axis); L_z = n_phi (I_res + x)
/// on the circular orbit of that L_z in the halo (R v_c(R) = L_z), v_R = v_z = z = 0.
pub fn phase_space_state(spec: &OrbitEnsembleSpec, theta: f64, x: f64) -> [f64; 6] {
    let res = &spec.resonance;
    let lz = res.order.n_phi as f64 * (res.slow_action() + x);
    let halo = &spec.host.halo;
    // R^2 / sqrt(R^2 + r_c^2) = L_z / v0: a quadratic in R^2
    let q = (lz / halo.v0).powi(2);
    let r = (0.5 * (q + (q * q + 4.0 * q * halo.r_core * halo.r_core).sqrt())).sqrt();
    let v = halo.circular_velocity(r);
    let phi = 0.5 * (theta + PI);
    let (s, c) = phi.sin_cos();
    [r * c, r * s, 0.0, -v * s, v * c, 0.0]
}

/// Where one placed subhalo's line was aimed and where the star really was at t_enc.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Placement {
    predicted: Vector3<f64>,
    impact_parameter: f64,
}

/// The right-hand side's state: the subhaloes switched on so far.
struct Field<'a, P> {
    host: &'a HostGalaxy,
    n_phi: f64,
    active: Vec<P>,
}

impl<P: Potential> Field<'_, P> {
    /// (x, v, X)' with X' = (x x a_sub)_z / n_phi, the subhaloes' torque on the slow action.
    #[inline]
    fn rhs(&self, t: f64, y: &[f64; 7]) -> [f64; 7] {
        let x = Vector3::new(y[0], y[1], y[2]);
        let mut a_sub = Vector3::zeros();
        for s in &self.active {
            a_sub += s.acceleration(&x, t);
        }
        let a = self.host.acceleration(&x, t) + a_sub;
        let torque = (x.x * a_sub.y - x.y * a_sub.x) / self.n_phi;
        [y[3], y[4], y[5], a.x, a.y, a.z, torque]
    }
}

/// The subhalo of `e` aimed from the star's state `y` at `t`, the start of its window: the
/// star's position and velocity at t_enc predicted as co-rotating with the bar, R_z(Omega_p
/// (t_enc - t)) applied to (x, v); the line passes at b_vec from the predicted position with
/// velocity w = u + v_pred (docs of `montecarlo::orbits`).
fn place(
    e: &PlannedEncounter,
    y: &[f64; 7],
    t: f64,
    spec: &OrbitEnsembleSpec,
) -> (Switched<MovingSubhalo>, Placement) {
    let angle = spec.host.bar.pattern_speed() * (e.encounter_time - t);
    let (s, c) = angle.sin_cos();
    let rotate = |a: f64, b: f64, z: f64| Vector3::new(c * a - s * b, s * a + c * b, z);
    let x = rotate(y[0], y[1], y[2]);
    let v = rotate(y[3], y[4], y[5]);
    let e_r = Vector3::new(x.x, x.y, 0.0).normalize();
    let e_phi = Vector3::new(-e_r.y, e_r.x, 0.0);
    let local = |w: &Vector3<f64>| w.x * e_r + w.y * e_phi + w.z * Vector3::z();
    let b_vec = local(&e.impact_vector);
    let u_vec = e.speed * local(&e.direction);
    let subhalo = MovingSubhalo {
        kind: spec.population.profile.kind,
        mass: e.mass,
        scale_radius: e.scale_radius,
        position_at_encounter: x + b_vec,
        velocity: u_vec + v,
        encounter_time: e.encounter_time,
    };
    (
        Switched {
            inner: subhalo,
            centre: e.encounter_time,
            full: 0.5 * e.half_window,
            zero: e.half_window,
            taper: Taper::Smooth,
        },
        Placement {
            predicted: x,
            impact_parameter: e.impact_vector.norm(),
        },
    )
}

/// One star's orbit through its encounters, read at the sample times (`montecarlo::orbits`).
/// Serialisable for the orbit checkpoint (`output::orbit_checkpoint`; JSON floats round-trip).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrbitStar {
    pub index: u64,
    /// The pendulum point it started from (theta, x), the pendulum ensemble's star `index`'s.
    pub initial: (f64, f64),
    pub encounters: u64,
    /// X, the subhaloes' integrated torque / n_phi from the earliest window's opening (at most
    /// `lead_in` before t = 0) to each output time, kpc km/s.
    pub torque_sums: Vec<f64>,
    /// (L_z(t) - L_z(0)) / n_phi at each output time, kpc km/s.
    pub action_changes: Vec<f64>,
    pub escaped: Vec<bool>,
    pub untrapped: Vec<bool>,
    /// The first sample time at which the unwrapped slow angle was outside (0, 2 pi).
    pub escape_time: Option<f64>,
    /// The unwrapped slow angle at the end, rad.
    pub final_slow_angle: f64,
    /// Over the encounters whose closest approach fell in the run: the largest and the summed
    /// square of |x(t_enc) - x_pred| / b (b the impact parameter aimed at), and of
    /// |x(t_enc) - x_pred| in kpc.
    pub mismatch_max: f64,
    pub mismatch_sum_sq: f64,
    pub mismatch_max_kpc: f64,
    pub mismatch_sum_sq_kpc: f64,
    pub placed: u64,
    /// The most subhaloes acting at once.
    pub most_active: u64,
    pub evaluations: u64,
}

/// Integrate star `index` (its stream, its encounters) over the run.
pub fn run_star(spec: &OrbitEnsembleSpec, index: u64) -> Result<OrbitStar, IntegrationError> {
    let (initial, planned) = draw_star(spec, index);
    integrate_star(spec, index, initial, &planned)
}

/// Star `index`'s draws: its pendulum point (theta, x), the pendulum ensemble's star `index`'s
/// (the same draws from the same stream, `StarState::new`, with the first waiting time), and
/// its encounters (`plan_encounters`).
pub fn draw_star(spec: &OrbitEnsembleSpec, index: u64) -> ((f64, f64), Vec<PlannedEncounter>) {
    let sampler = ExactSampler::new(&spec.resonance, &spec.population, spec.frame);
    let dynamics = StarDynamics {
        mode: Mode::Pendulum,
        pendulum: spec.resonance.pendulum(),
        max_step: spec.resonance.libration_period(),
        single_kick_threshold: f64::INFINITY,
    };
    let mut star = StarState::new(spec.seed, index, spec.initial, &dynamics, &sampler);
    let planned = plan_encounters(spec, &mut star.rng, star.next_encounter);
    ((star.theta, star.x), planned)
}

/// Integrate the star that starts from pendulum point `initial` (theta, x) through `planned`
/// (time order, windows within [0, duration] at their start), in the spec's frame.
pub fn integrate_star(
    spec: &OrbitEnsembleSpec,
    index: u64,
    initial: (f64, f64),
    planned: &[PlannedEncounter],
) -> Result<OrbitStar, IntegrationError> {
    match spec.frame {
        KickFrame::FixedCentre => integrate_in(spec, index, initial, planned, |s| s),
        KickFrame::GalacticCentre => integrate_in(spec, index, initial, planned, CentreFrame),
    }
}

fn integrate_in<P: Potential + WindowEnd>(
    spec: &OrbitEnsembleSpec,
    index: u64,
    initial: (f64, f64),
    planned: &[PlannedEncounter],
    wrap: impl Fn(Switched<MovingSubhalo>) -> P,
) -> Result<OrbitStar, IntegrationError> {
    let y6 = phase_space_state(spec, initial.0, initial.1);
    let y0 = [y6[0], y6[1], y6[2], y6[3], y6[4], y6[5], 0.0];

    let field = RefCell::new(Field {
        host: &spec.host,
        n_phi: spec.resonance.order.n_phi as f64,
        active: Vec::new(),
    });
    let mut placements: Vec<Option<Placement>> = vec![None; planned.len()];
    // Each subhalo is placed at the last multiple of the placement interval before its window
    // opens (its force is 0 until then): one event per interval, not one per encounter.
    let interval = placement_interval();
    let mut slots: Vec<(f64, Vec<usize>)> = Vec::new();
    for (i, e) in planned.iter().enumerate() {
        let start = e.encounter_time - e.half_window;
        let slot = ((start / interval).ceil() - 1.0).max(0.0);
        if slot == 0.0 {
            let (s, p) = place(e, &y0, 0.0, spec);
            field.borrow_mut().active.push(wrap(s));
            placements[i] = Some(p);
        } else {
            let t = slot * interval;
            match slots.last_mut() {
                Some((last, members)) if *last == t => members.push(i),
                _ => slots.push((t, vec![i])),
            }
        }
    }
    // planned is in t_enc order, not window-opening order: sort the slots (stable)
    slots.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, Vec<usize>)> = Vec::with_capacity(slots.len());
    for (t, members) in slots {
        match merged.last_mut() {
            Some((last, m)) if *last == t => m.extend(members),
            _ => merged.push((t, members)),
        }
    }
    let events: Vec<f64> = merged.iter().map(|s| s.0).collect();
    // The step cap where it can bind (`STEP_WINDOW_CROSSINGS`)
    let natural = 2.0 * PI / (20.0 * spec.host.bar.pattern_speed());
    let windows: Vec<StepWindow> = planned
        .iter()
        .filter(|e| e.crossing_time() / STEPS_PER_CROSSING < natural)
        .map(|e| {
            let tau = e.crossing_time();
            StepWindow {
                start: (e.encounter_time - STEP_WINDOW_CROSSINGS * tau).max(0.0),
                end: (e.encounter_time + STEP_WINDOW_CROSSINGS * tau).min(spec.duration),
                max_step: tau / STEPS_PER_CROSSING,
            }
        })
        .filter(|w| w.end > w.start)
        .collect();
    let samples = spec.sample_times();
    let mut outputs = samples.clone();
    let reached: Vec<usize> = (0..planned.len())
        .filter(|&i| planned[i].encounter_time < spec.duration)
        .collect();
    outputs.extend(reached.iter().map(|&i| planned[i].encounter_time));
    let mut most_active = field.borrow().active.len();
    let integrator = Dop853::with_tolerance(spec.tolerance);
    // The windows that open before t = 0 (`[orbits] lead_in_gyr`), placed at t = 0 from the
    // initial state: the orbit through them is integrated backwards from that state, z(s) =
    // y(-s) for s from 0 to the earliest opening, dz/ds = -f(-s, z), so that their torque
    // before t = 0 counts in X and each encounter's kick is whole, as the pendulum's is. The
    // star is at its pendulum point at t = 0 all the same.
    let opening = planned
        .iter()
        .map(|e| e.encounter_time - e.half_window)
        .fold(0.0, f64::min);
    let (torque_before, evaluations_before) = if opening < 0.0 {
        let back = integrator.integrate(
            |s, z: &[f64; 7]| field.borrow().rhs(-s, z).map(|d| -d),
            0.0,
            y0,
            -opening,
            &[],
            &[],
        )?;
        // X(opening) = -(the torque's integral from the opening to 0)
        (-back.y[6], back.evaluations)
    } else {
        (0.0, 0)
    };
    let sol = integrator.integrate_with_events(
        |t, y: &[f64; 7]| field.borrow().rhs(t, y),
        0.0,
        y0,
        spec.duration,
        &windows,
        &outputs,
        &events,
        |k, t, y| {
            let mut f = field.borrow_mut();
            // a subhalo past its window acts no more: drop it
            f.active.retain(|a| a.end() > t);
            for &i in &merged[k].1 {
                let (s, p) = place(&planned[i], y, t, spec);
                f.active.push(wrap(s));
                placements[i] = Some(p);
            }
            most_active = most_active.max(f.active.len());
        },
    )?;

    // The slow angle, unwrapped along the samples; escape: first sample outside (0, 2 pi).
    let omega_p = spec.host.bar.pattern_speed();
    let n_phi = spec.resonance.order.n_phi as f64;
    let lz = |y: &[f64; 7]| y[0] * y[4] - y[1] * y[3];
    let lz0 = lz(&y0);
    let mut angle = slow_angle(&y0, omega_p, 0.0);
    let outside = |a: f64| a <= 0.0 || a >= 2.0 * PI;
    let mut escape_time = outside(angle).then_some(0.0);
    let output_times = spec.output_times();
    let mut at_output = Vec::with_capacity(output_times.len());
    let mut next_output = 0;
    for (y, &t) in sol.outputs[..samples.len()].iter().zip(&samples) {
        let raw = slow_angle(y, omega_p, t);
        angle = raw + 2.0 * PI * ((angle - raw) / (2.0 * PI)).round();
        if escape_time.is_none() && outside(angle) {
            escape_time = Some(t);
        }
        if next_output < output_times.len() && t == output_times[next_output] {
            at_output.push((
                y[6] + torque_before,
                (lz(y) - lz0) / n_phi,
                escape_time.is_some(),
                outside(angle),
            ));
            next_output += 1;
        }
    }
    debug_assert_eq!(at_output.len(), output_times.len());
    let (mut max, mut sum_sq, mut max_kpc, mut sum_sq_kpc) = (0.0f64, 0.0, 0.0f64, 0.0);
    for (&i, y) in reached.iter().zip(&sol.outputs[samples.len()..]) {
        if let Some(p) = placements[i] {
            let d = (Vector3::new(y[0], y[1], y[2]) - p.predicted).norm();
            let rel = d / p.impact_parameter;
            max = max.max(rel);
            sum_sq += rel * rel;
            max_kpc = max_kpc.max(d);
            sum_sq_kpc += d * d;
        }
    }
    Ok(OrbitStar {
        index,
        initial,
        encounters: planned.len() as u64,
        torque_sums: at_output.iter().map(|o| o.0).collect(),
        action_changes: at_output.iter().map(|o| o.1).collect(),
        escaped: at_output.iter().map(|o| o.2).collect(),
        untrapped: at_output.iter().map(|o| o.3).collect(),
        escape_time,
        final_slow_angle: angle,
        mismatch_max: max,
        mismatch_sum_sq: sum_sq,
        mismatch_max_kpc: max_kpc,
        mismatch_sum_sq_kpc: sum_sq_kpc,
        placed: reached.len() as u64,
        most_active: most_active as u64,
        evaluations: (sol.evaluations + evaluations_before) as u64,
    })
}

/// The end of a placed subhalo's window (its force is 0 from then on).
trait WindowEnd {
    fn end(&self) -> f64;
}

impl WindowEnd for Switched<MovingSubhalo> {
    fn end(&self) -> f64 {
        Switched::end(self)
    }
}

impl<P: WindowEnd> WindowEnd for CentreFrame<P> {
    fn end(&self) -> f64 {
        self.0.end()
    }
}

/// 2 (phi - Omega_p t), rad, phi = atan2(y, x) in (-pi, pi] (not reduced: the caller unwraps).
fn slow_angle(y: &[f64; 7], omega_p: f64, t: f64) -> f64 {
    2.0 * (y[1].atan2(y[0]) - omega_p * t)
}
