//! Encounters per second per core of the exact sampler, and the ratio to a reference loop
//! (`cargo bench --bench encounters`). Plain `harness = false` timing: one thread, the fiducial
//! CDM population (1e5..1e10 M_sun, Plummer, fixed centre and tidal).
//!
//! Reference loop: the random draws alone that one accepted encounter needs at minimum (one
//! uniform for the mass, two normals + one uniform for the speed, one uniform for the Fisher
//! cosine, two uniform pairs for the two disc points, one exponential for the waiting time),
//! with no rejection and no arithmetic: the floor any exact sampler built on these draws pays.
//!
//! Then the cost of one star-Gyr of the fiducial pendulum run (centre start, 256 steps per
//! libration) with the exact sampler and with the hybrid sampler at three `weak_kick_limit`s,
//! in seconds and in units of the reference loop's time per encounter (i.e. how many bare
//! encounter draws one star-Gyr costs), and the hybrid's one-off construction time.

use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler, KickModel};
use erasure::montecarlo::hybrid::HybridSampler;
use erasure::montecarlo::star::{Initial, Mode, StarDynamics, StarState, single_kick_threshold};
use erasure::rng::star_stream;
use rand::RngExt;
use rand_distr::{Distribution, Exp1, StandardNormal};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let scenario = erasure::scenario::load(None).expect("embedded scenario");
    let resonance = scenario.resonance().expect("fiducial resonance");
    let population = scenario.population();
    let n: u64 = 20_000_000;

    let mut rng = star_stream(1, 0);
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..n {
        let a: f64 = rng.random();
        let z1: f64 = StandardNormal.sample(&mut rng);
        let z2: f64 = StandardNormal.sample(&mut rng);
        let b: f64 = rng.random();
        let c: f64 = rng.random();
        let d: f64 = rng.random();
        let e: f64 = rng.random();
        let f: f64 = rng.random();
        let g: f64 = rng.random();
        let x: f64 = Exp1.sample(&mut rng);
        acc += a + z1 + z2 + b + c + d + e + f + g + x;
    }
    black_box(acc);
    let reference = n as f64 / t.elapsed().as_secs_f64();
    println!("reference loop (the draws alone): {reference:.3e} per s per core");

    for kick in [KickModel::FixedCentre, KickModel::Tidal] {
        let sampler = ExactSampler::new(&resonance, &population, kick);
        let mut rng = star_stream(1, 0);
        let t = Instant::now();
        let mut acc = 0.0;
        for _ in 0..n {
            let e = sampler.sample(&mut rng);
            let gap: f64 = Exp1.sample(&mut rng);
            acc += e.delta_i + gap;
        }
        black_box(acc);
        let rate = n as f64 / t.elapsed().as_secs_f64();
        println!(
            "exact sampler, {kick:?}: {rate:.3e} encounters per s per core; ratio to reference {:.2}",
            rate / reference
        );
    }

    let dynamics = StarDynamics {
        mode: Mode::Pendulum,
        pendulum: resonance.pendulum(),
        max_step: resonance.libration_period() / 256.0,
        single_kick_threshold: single_kick_threshold(resonance.half_width()),
    };
    let gyr = erasure::units::from_gyr(1.0);
    // seconds per star-Gyr of `sampler` over `stars` stars of one Gyr each
    fn per_star_gyr<S: EncounterSampler>(s: &S, d: &StarDynamics, stars: u64, gyr: f64) -> f64 {
        let t = Instant::now();
        let mut acc = 0.0;
        for i in 0..stars {
            let mut star = StarState::new(1, i, Initial::Centre, d, s);
            star.advance_to(gyr, d, s);
            acc += star.x;
        }
        black_box(acc);
        t.elapsed().as_secs_f64() / stars as f64
    }
    for kick in [KickModel::FixedCentre, KickModel::Tidal] {
        let exact = ExactSampler::new(&resonance, &population, kick);
        let cost = per_star_gyr(&exact, &dynamics, 4, gyr);
        println!(
            "{kick:?} exact: {cost:.3e} s per star-Gyr = {:.3e} reference draws",
            cost * reference
        );
        for limit in [0.01, 0.02, 0.05] {
            let t = Instant::now();
            let hybrid =
                HybridSampler::new(&resonance, &population, kick, limit, dynamics.max_step);
            let build = t.elapsed().as_secs_f64();
            let h = per_star_gyr(&hybrid, &dynamics, 400, gyr);
            println!(
                "{kick:?} hybrid, weak_kick_limit {limit}: {h:.3e} s per star-Gyr = {:.3e} reference draws; {:.0}x faster than exact; built in {build:.3} s",
                h * reference,
                cost / h
            );
        }
    }
}
