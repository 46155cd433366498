//! One star: its state (plain, serialisable: a checkpoint restores it bit for bit), its initial
//! condition, and its advance through the encounter process (docs/design.md 2.5).
//!
//! Order of the draws from the star's stream `crate::rng::star_stream(seed, index)`:
//! 1. the initial condition (`centre`: none; `island`: pairs (U_theta, U_x) until one is inside
//!    the separatrix; `orbit`: one U for the phase);
//! 2. the first waiting time E_1 ~ Exp(1), t_1 = E_1 / Gamma;
//! 3. at each encounter, the encounter's draws (`encounter/mod.rs`), then the next waiting time.
//!
//! Encounters imposed at given times (`StarState::force_encounters`, the rare-event
//! conditioning of `rare.rs`) draw nothing from this stream: they are merged in time order with
//! the sampled ones and applied the same way.
//!
//! Stepping (`mode = "pendulum"`): the pendulum is advanced over a fixed grid of steps of length
//! dt <= tau_lib / steps_per_libration by Yoshida's fourth-order symplectic scheme
//! (`Pendulum::advance`); the kicks whose sampled times fall in a step (t_n, t_n + dt] are applied
//! at its end, in time order, with theta frozen (kicks are impulsive and change x only). So a kick
//! acts on the libration phase it would have met up to dt later: the step's only approximation,
//! which `tests/physics/montecarlo_dynamics.rs` shows is not measurable by halving dt. First passage
//! (H > epsilon) is tested after every kick, and the escape time is that kick's sampled time.
//!
//! `mode = "free"`: no pendulum; x performs the pure kick random walk and the "separatrix" is the
//! pair of walls x = +-Delta I_half, used only for bookkeeping (escape = first |x| > Delta I_half).
//! Free mode takes one step per output interval, except with a sampler that has a weak part.
//!
//! With a weak part (the hybrid sampler, `montecarlo::hybrid`), free mode is stepped like pendulum mode,
//! and within a step each stretch between consecutive kicks (and the last one, up to the step's
//! end) first receives the weak Gaussian sums: 3'. before each event's draws, the weak draws of
//! the stretch ending at it (`EncounterSampler::add_weak_sums`: one normal per mass bin), then,
//! if the star has not escaped, one U for the Brownian-bridge crossing test (`weak_walk`); the
//! event itself may be a rejected proposal (no kick, not counted as an encounter).

use super::encounter::{Encounter, EncounterSampler, mass_bin};
use crate::resonance::Pendulum;
use crate::rng::{Pcg64, star_stream};
use rand::RngExt;
use rand_distr::{Distribution, Exp1};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Pendulum dynamics between kicks, or pure diffusion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    Pendulum,
    Free,
}

/// Where the stars start.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Initial {
    /// At the stable point, theta = 0, x = 0 (J = 0).
    Centre,
    /// Uniform over the island's phase-space area (uniform in J over [0, J_sep]).
    Island,
    /// On the libration orbit J = amplitude J_sep, uniform in its phase (time along the orbit).
    Orbit { amplitude: f64 },
}

/// What a star needs to know about its dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StarDynamics {
    pub mode: Mode,
    pub pendulum: Pendulum,
    /// The longest pendulum step, internal time (tau_lib / steps_per_libration).
    pub max_step: f64,
    /// A kick with |Delta I| >= this alone is a "single-kick" escape when it carries the star out
    /// (kpc km/s; `single_kick_threshold`).
    pub single_kick_threshold: f64,
}

/// The "single kick" threshold: half the half-width. The diffusion picture assumes kicks much
/// smaller than Delta I_half; an escaping kick of at least Delta I_half / 2 is a macroscopic jump
/// across a large part of the island, not the last of many small steps.
pub fn single_kick_threshold(half_width: f64) -> f64 {
    0.5 * half_width
}

/// The state of one star being stepped: what `advance_to` changes, encounter by encounter, and
/// what a checkpoint stores per star (inside a [`Flight`](super::checkpoint::Flight)). Times
/// internal, x and sums kpc km/s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StarState {
    pub index: u64,
    /// The time the state refers to.
    pub time: f64,
    /// Libration angle from the stable point, wrapped to (-pi, pi].
    pub theta: f64,
    /// x = I - I_res.
    pub x: f64,
    /// X = the sum of all kicks Delta I received (what D_measured is built from).
    pub kick_sum: f64,
    /// Has the star ever passed above the separatrix (H > epsilon; free mode: |x| > Delta I_half)?
    pub escaped: bool,
    /// The time of that first passage (None if none).
    pub escape_time: Option<f64>,
    /// Did the escaping kick alone have |Delta I| >= the single-kick threshold?
    pub escaped_by_single_kick: bool,
    /// Currently outside the separatrix (a circulating star can be kicked back in).
    pub untrapped: bool,
    /// The kick of largest |Delta I| so far.
    pub largest_kick: Encounter,
    /// Sum of Delta I per mass bin (`EncounterSampler::mass_bin_edges`).
    pub bin_sums: Vec<f64>,
    pub encounters: u64,
    /// The absolute time of the next encounter.
    pub next_encounter: f64,
    pub rng: Pcg64,
    /// Encounters imposed at given times on top of the process (`rare.rs`: the k encounters of a
    /// rare class), latest first so the next one is `last()`; empty for an ordinary star (and
    /// then left out of a checkpoint, which therefore reads as before).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub forced: Vec<(f64, Encounter)>,
}

impl StarState {
    /// Star `index` of the ensemble run with `seed`, at t = 0.
    pub fn new<S: EncounterSampler>(
        seed: u64,
        index: u64,
        initial: Initial,
        dynamics: &StarDynamics,
        sampler: &S,
    ) -> Self {
        let mut rng = star_stream(seed, index);
        let p = &dynamics.pendulum;
        let (theta, x) = match initial {
            Initial::Centre => (0.0, 0.0),
            Initial::Island => loop {
                // uniform on the box [-pi, pi) x [-Delta I_half, Delta I_half), kept if inside
                let theta = PI * (2.0 * rng.random::<f64>() - 1.0);
                let x = p.half_width() * (2.0 * rng.random::<f64>() - 1.0);
                if p.is_trapped(theta, x) {
                    break (theta, x);
                }
            },
            Initial::Orbit { amplitude } => {
                let j = amplitude * p.separatrix_action();
                let phase: f64 = rng.random();
                orbit_point(p, j, phase)
            }
        };
        let gap: f64 = Exp1.sample(&mut rng);
        let mut state = Self {
            index,
            time: 0.0,
            theta,
            x,
            kick_sum: 0.0,
            escaped: false,
            escape_time: None,
            escaped_by_single_kick: false,
            untrapped: false,
            largest_kick: Encounter::default(),
            bin_sums: vec![0.0; sampler.mass_bin_edges().len() - 1],
            encounters: 0,
            next_encounter: gap / sampler.rate(),
            rng,
            forced: Vec::new(),
        };
        state.untrapped = state.is_outside(dynamics);
        state
    }

    /// Impose `events` (time, encounter), internal times after `self.time`, on top of the
    /// process: each is applied at its time exactly as a sampled kick would be (after the weak
    /// sums of the stretch ending at it, theta frozen within the step, first passage tested), and
    /// draws nothing from the star's stream, so the ordinary process's draws are unchanged.
    pub fn force_encounters(&mut self, mut events: Vec<(f64, Encounter)>) {
        events.append(&mut self.forced);
        events.sort_by(|a, b| b.0.total_cmp(&a.0));
        self.forced = events;
    }

    /// Outside the separatrix now? (free mode: outside the walls)
    pub fn is_outside(&self, dynamics: &StarDynamics) -> bool {
        let p = &dynamics.pendulum;
        match dynamics.mode {
            Mode::Pendulum => !p.is_trapped(self.theta, self.x),
            Mode::Free => self.x.abs() > p.half_width(),
        }
    }

    /// H = |alpha| x^2 / 2 - epsilon cos(theta) now, (km/s)^2.
    pub fn energy(&self, dynamics: &StarDynamics) -> f64 {
        dynamics.pendulum.energy(self.theta, self.x)
    }

    /// Advance to `t_end` (>= self.time), over ceil((t_end - t)/max_step) equal steps.
    pub fn advance_to<S: EncounterSampler>(
        &mut self,
        t_end: f64,
        dynamics: &StarDynamics,
        sampler: &S,
    ) {
        let span = t_end - self.time;
        if span <= 0.0 {
            return;
        }
        // free mode needs no steps unless a sampler draws weak sums (they are drawn per step)
        let stepped = dynamics.mode == Mode::Pendulum || sampler.weak_variance_rate() > 0.0;
        let (steps, dt) = if stepped {
            let n = (span / dynamics.max_step).ceil().max(1.0);
            (n as u64, span / n)
        } else {
            (1, span)
        };
        let t0 = self.time;
        for n in 1..=steps {
            let t_next = if n == steps {
                t_end
            } else {
                t0 + n as f64 * dt
            };
            if dynamics.mode == Mode::Pendulum {
                dynamics
                    .pendulum
                    .advance(&mut self.theta, &mut self.x, t_next - self.time);
                self.theta = wrap_angle(self.theta);
            }
            self.kick_until(self.time, t_next, dynamics, sampler);
            self.time = t_next;
        }
        self.untrapped = self.is_outside(dynamics);
    }

    /// Apply, in time order, every kick with sampled time in (t_start, t_next], theta frozen;
    /// with a weak part, its Gaussian sum over each stretch between kicks before the kick that
    /// ends it, and over the last stretch up to t_next.
    #[inline]
    fn kick_until<S: EncounterSampler>(
        &mut self,
        t_start: f64,
        t_next: f64,
        dynamics: &StarDynamics,
        sampler: &S,
    ) {
        let weak = sampler.weak_variance_rate() > 0.0;
        // the next imposed encounter (`force_encounters`), +inf without one
        let mut t_forced = self.forced.last().map_or(f64::INFINITY, |f| f.0);
        if !weak && self.next_encounter > t_next && t_forced > t_next {
            return;
        }
        let p = &dynamics.pendulum;
        let edges = sampler.mass_bin_edges();
        let rate = sampler.rate();
        // H > epsilon  <=>  x^2 > (2/|alpha|)(epsilon + epsilon cos theta): one multiply per kick.
        let x2_limit = match dynamics.mode {
            Mode::Pendulum => 2.0 * p.epsilon * (1.0 + self.theta.cos()) / p.stiffness,
            Mode::Free => p.half_width() * p.half_width(),
        };
        let mut t_last = t_start;
        loop {
            let forced_first = t_forced < self.next_encounter;
            let t_kick = if forced_first {
                t_forced
            } else {
                self.next_encounter
            };
            if t_kick > t_next {
                break;
            }
            if weak {
                self.weak_walk(t_kick - t_last, t_kick, x2_limit, sampler);
                t_last = t_kick;
            }
            let event = if forced_first {
                let (_, e) = self.forced.pop().expect("t_forced is finite");
                t_forced = self.forced.last().map_or(f64::INFINITY, |f| f.0);
                Some(e)
            } else {
                let e = sampler.next_event(&mut self.rng);
                let gap: f64 = Exp1.sample(&mut self.rng);
                self.next_encounter += gap / rate;
                e
            };
            if let Some(e) = event {
                self.x += e.delta_i;
                self.kick_sum += e.delta_i;
                self.bin_sums[mass_bin(edges, e.mass)] += e.delta_i;
                self.encounters += 1;
                if e.delta_i.abs() > self.largest_kick.delta_i.abs() {
                    self.largest_kick = e;
                }
                if !self.escaped && self.x * self.x > x2_limit {
                    self.escaped = true;
                    self.escape_time = Some(t_kick);
                    self.escaped_by_single_kick = e.delta_i.abs() >= dynamics.single_kick_threshold;
                }
            }
        }
        if weak {
            self.weak_walk(t_next - t_last, t_next, x2_limit, sampler);
        }
    }

    /// The weak Gaussian sums over a stretch of length `dt` ending at `t_end` (theta frozen, the
    /// barrier |x| = sqrt(x2_limit)). First passage: the endpoint, and, if it is inside, a
    /// crossing within the stretch with the Brownian-bridge probability of a path from x_a to
    /// x_b with variance s^2 = 2 D_weak dt, 1 - (1 - e^{-2 a_+ b_+ / s^2})(1 - e^{-2 a_- b_- / s^2}),
    /// a, b the distances of x_a, x_b to the upper (+) and lower (-) barrier (the product treats
    /// the two barriers as independent, which errs by terms ~e^{-2 (2 x_lim)^2 / s^2}): one U,
    /// drawn whenever the star has not escaped. Discrete monitoring without it would shift the
    /// barrier outwards by about 0.58 s (Broadie, Glasserman & Kou 1997).
    #[inline]
    fn weak_walk<S: EncounterSampler>(&mut self, dt: f64, t_end: f64, x2_limit: f64, sampler: &S) {
        if dt <= 0.0 {
            return;
        }
        let x_a = self.x;
        let total = sampler.add_weak_sums(&mut self.rng, dt, &mut self.bin_sums);
        self.x += total;
        self.kick_sum += total;
        if self.escaped {
            return;
        }
        if self.x * self.x > x2_limit {
            self.escaped = true;
            self.escape_time = Some(t_end);
            return;
        }
        let limit = x2_limit.sqrt();
        let s2 = sampler.weak_variance_rate() * dt;
        let (up_a, up_b) = ((limit - x_a).max(0.0), limit - self.x);
        let (down_a, down_b) = ((limit + x_a).max(0.0), limit + self.x);
        let stay =
            (1.0 - (-2.0 * up_a * up_b / s2).exp()) * (1.0 - (-2.0 * down_a * down_b / s2).exp());
        let u: f64 = self.rng.random();
        if u >= stay {
            self.escaped = true;
            self.escape_time = Some(t_end);
        }
    }
}

/// theta wrapped to (-pi, pi].
fn wrap_angle(theta: f64) -> f64 {
    if theta > -PI && theta <= PI {
        return theta;
    }
    let t = theta - 2.0 * PI * (theta / (2.0 * PI)).round();
    if t <= -PI { t + 2.0 * PI } else { t }
}

/// The point at fraction `phase` in [0, 1) of the period along the libration orbit of action
/// `j`, starting from (theta = 0, x = x_max): integrated with 4096 fourth-order steps per period
/// (energy error ~1e-12 epsilon), so the phase is uniform in time along the orbit.
pub fn orbit_point(p: &Pendulum, j: f64, phase: f64) -> (f64, f64) {
    if j <= 0.0 {
        return (0.0, 0.0);
    }
    let h = p.energy_of_action(j);
    // j > 0 gives h > -epsilon: the contour reaches theta = 0
    let x_max = p.contour_momentum(0.0, h).unwrap_or(0.0);
    let period = 2.0 * PI / p.libration_frequency(j);
    let t = phase * period;
    let n = (4096.0 * phase).ceil().max(1.0) as usize;
    let dt = t / n as f64;
    let (mut theta, mut x) = (0.0, x_max);
    for _ in 0..n {
        p.advance(&mut theta, &mut x, dt);
    }
    (theta, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        for &t in &[0.0, PI, -PI, 3.0 * PI, -7.5, 100.0, -100.0] {
            let w = wrap_angle(t);
            assert!(w > -PI && w <= PI + 1e-12, "{t} -> {w}");
            assert!(((t - w) / (2.0 * PI) - ((t - w) / (2.0 * PI)).round()).abs() < 1e-9);
        }
    }

    #[test]
    fn orbit_point_stays_on_its_energy_surface() {
        let p = Pendulum::new(0.4, 529.0);
        let j = 0.5 * p.separatrix_action();
        let h = p.energy_of_action(j);
        for &phase in &[0.0, 0.13, 0.5, 0.77, 0.999] {
            let (theta, x) = orbit_point(&p, j, phase);
            assert!((p.energy(theta, x) - h).abs() < 1e-9 * p.epsilon);
        }
        // half a period from (0, x_max) is (0, -x_max)
        let (theta, x) = orbit_point(&p, j, 0.5);
        assert!(theta.abs() < 1e-6 && x < 0.0);
    }
}
