//! Encounters per second per core of the exact sampler, and the ratio to a reference loop
//! (`cargo bench --bench encounters`; `-- exact` for the first three lines only, e.g. under
//! `perf record`). Plain `harness = false` timing: one thread, the fiducial CDM population
//! (1e5..1e10 M_sun, Plummer, fixed centre and tidal), 2e7 encounters per loop. Times are the
//! thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), so a core shared with other jobs slows the
//! figures less than it would the wall clock; it still slows them (shared caches, a sibling
//! hyperthread), which is why every figure is also given as a ratio to the reference loop
//! measured in the same run.
//!
//! Reference loop: a fixed yardstick of the machine's speed, ten bare random draws (seven
//! uniforms, two normals and one exponential, rand_distr's ziggurats) per iteration with no
//! rejection and no arithmetic; about what one encounter of the exact sampler draws (one
//! exponential for the mass, one uniform and ~2.8 exponentials for the speed, one exponential
//! for the Fisher cosine, ~2.5 uniforms for the disc point, one exponential for the waiting
//! time: ~9.3 draws for fixed-centre kicks, ~11.9 for tidal ones), so a ratio near 1 would mean
//! the sampler costs no more than its draws. The loop is kept unchanged across versions so that
//! ratios compare.
//!
//! Then the cost of one star-Gyr of the fiducial pendulum run (centre start, 256 steps per
//! libration) with the exact sampler and with the hybrid sampler at three `weak_kick_limit`s,
//! in CPU seconds and in units of the reference loop's time per iteration (i.e. how many
//! reference iterations one star-Gyr costs), and the hybrid's one-off construction time (wall:
//! its quadratures run on rayon's threads).

use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler};
use erasure::montecarlo::hybrid::HybridSampler;
use erasure::montecarlo::star::{Initial, Mode, StarDynamics, StarState, single_kick_threshold};
use erasure::rng::star_stream;
use erasure::subhalo::KickFrame;
use rand::RngExt;
use rand_distr::{Distribution, Exp1, StandardNormal};
use std::hint::black_box;

/// CPU time of this thread, s: on a shared machine the wall clock also counts the time the
/// thread waits for a core, which the CPU clock does not (the figures are per core).
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

fn main() {
    let scenario = erasure::scenario::load(None).expect("embedded scenario");
    let resonance = scenario.resonance().expect("fiducial resonance");
    let population = scenario.population();
    let n: u64 = 20_000_000;
    // `cargo bench --bench encounters -- exact`: the reference and exact-sampler loops only
    // (for profiling: `perf record -g target/release/deps/encounters-* exact`)
    let exact_only = std::env::args().any(|a| a == "exact");

    let mut rng = star_stream(1, 0);
    let t = cpu_seconds();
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
    let reference = n as f64 / (cpu_seconds() - t);
    println!("reference loop (ten bare draws): {reference:.3e} iterations per CPU s per core");

    for kick in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        let sampler = ExactSampler::new(&resonance, &population, kick);
        let mut rng = star_stream(1, 0);
        let t = cpu_seconds();
        let mut acc = 0.0;
        for _ in 0..n {
            let e = sampler.sample(&mut rng);
            let gap: f64 = Exp1.sample(&mut rng);
            acc += e.delta_i + gap;
        }
        black_box(acc);
        let rate = n as f64 / (cpu_seconds() - t);
        println!(
            "exact sampler, {kick:?}: {rate:.3e} encounters per CPU s per core; ratio to reference {:.2}",
            rate / reference
        );
    }

    if exact_only {
        return;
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
        let t = cpu_seconds();
        let mut acc = 0.0;
        for i in 0..stars {
            let mut star = StarState::new(1, i, Initial::Centre, d, s);
            star.advance_to(gyr, d, s);
            acc += star.x;
        }
        black_box(acc);
        (cpu_seconds() - t) / stars as f64
    }
    for kick in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        let exact = ExactSampler::new(&resonance, &population, kick);
        let cost = per_star_gyr(&exact, &dynamics, 4, gyr);
        println!(
            "{kick:?} exact: {cost:.3e} CPU s per star-Gyr = {:.3e} reference iterations",
            cost * reference
        );
        for limit in [0.01, 0.02, 0.05] {
            // wall time: the construction's quadratures run on rayon's threads
            let t = std::time::Instant::now();
            let hybrid =
                HybridSampler::new(&resonance, &population, kick, limit, dynamics.max_step);
            let build = t.elapsed().as_secs_f64();
            let h = per_star_gyr(&hybrid, &dynamics, 400, gyr);
            println!(
                "{kick:?} hybrid, weak_kick_limit {limit}: {h:.3e} CPU s per star-Gyr = {:.3e} reference iterations; {:.0}x faster than exact; built in {build:.3} s wall",
                h * reference,
                cost / h
            );
        }
    }
}
