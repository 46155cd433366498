//! Encounters per second per core of the exact sampler, and the ratio to a reference loop
//! (`cargo bench --bench encounters`). Plain `harness = false` timing: one thread, the fiducial
//! CDM population (1e5..1e10 M_sun, Plummer, fixed centre and tidal).
//!
//! Reference loop: the random draws alone that one accepted encounter needs at minimum (one
//! uniform for the mass, two normals + one uniform for the speed, one uniform for the Fisher
//! cosine, two uniform pairs for the two disc points, one exponential for the waiting time),
//! with no rejection and no arithmetic: the floor any exact sampler built on these draws pays.

use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler, KickModel};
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
}
