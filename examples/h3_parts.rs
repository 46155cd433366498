use erasure::montecarlo::encounter::*;
use erasure::rng::star_stream;
use std::hint::black_box;
use std::time::Instant;
fn main() {
    let scenario = erasure::scenario::load(None).unwrap();
    let pop = scenario.population();
    let n = 10_000_000u64;
    let ms = MassSampler::new(&pop.mass_function);
    let mut rng = star_stream(1, 0);
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        a += ms.sample(&mut rng);
    }
    black_box(a);
    println!("mass {:.1} ns", t.elapsed().as_secs_f64() / n as f64 * 1e9);
    let sp = FluxSpeedSampler::new(pop.velocities.star_speed, pop.velocities.sigma);
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        a += sp.sample(&mut rng);
    }
    black_box(a);
    println!("speed {:.1} ns", t.elapsed().as_secs_f64() / n as f64 * 1e9);
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        a += fisher_cosine(&mut rng, 1.7);
    }
    black_box(a);
    println!(
        "fisher {:.1} ns",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        a += unit_disc_point(&mut rng).0;
    }
    black_box(a);
    println!("disc {:.1} ns", t.elapsed().as_secs_f64() / n as f64 * 1e9);
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        a += relative_velocity_direction(&mut rng, 1.7).x;
    }
    black_box(a);
    println!(
        "direction {:.1} ns",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        a += ms.sample(&mut rng);
    }
    black_box(a);
    println!(
        "mass again {:.1} ns",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
}
#[allow(dead_code)]
fn unused() {}
