use erasure::rng::star_stream;
use rand::RngExt;
use std::hint::black_box;
use std::time::Instant;
fn main() {
    let n = 10_000_000u64;
    let mut rng = star_stream(1, 0);
    let (lo, hi, inv) = (3.16e-5f64, 1e-9f64, -1.0 / 0.9f64);
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        let u: f64 = rng.random();
        a += ((lo + u * (hi - lo)).ln() * inv).exp();
    }
    black_box(a);
    println!("lnexp {:.1} ns", t.elapsed().as_secs_f64() / n as f64 * 1e9);
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        let u: f64 = rng.random();
        a += (lo + u * (hi - lo)).powf(inv);
    }
    black_box(a);
    println!("powf {:.1} ns", t.elapsed().as_secs_f64() / n as f64 * 1e9);
    let t = Instant::now();
    let mut a = 0.0;
    for _ in 0..n {
        let u: f64 = rng.random();
        a += u;
    }
    black_box(a);
    println!(
        "uniform {:.1} ns",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
}
