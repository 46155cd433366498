//! What the orbit ensemble loses by shortening the windows that would open before t = -lead_in
//! (`montecarlo::orbits`: an encounter at t_enc < 2 K tau - lead_in acts over t_enc +- (t_enc +
//! lead_in) only, full strength within half that), measured two ways on the stars' own draws:
//!
//! - the impulse proxy, over many stars (no orbit integrated): each encounter's kick
//!   Delta I = R_res (Delta v . e_phi) / n_phi from its sampled (M, b_vec, u) in the star's
//!   local frame, times the share g(h/tau) of a straight line's perpendicular impulse its
//!   switched window keeps (integrated numerically; the whole window keeps g(2K)); the share of
//!   sum (g Delta I)^2 lost against whole windows over the first Gyr and over the run;
//! - the orbits, over fewer stars: <X^2> at each output time of the first Gyr at several
//!   `[orbits] lead_in_gyr` (paired: the same stars and draws, only the windows' lengths
//!   differ), against the default 2 Gyr.
//!
//! `cargo run --release --locked --example orbit_window_start -- [SCENARIO] [PROXY_STARS]
//! [ORBIT_STARS]` (default scenarios/orbit_comparison.toml, 2000 and 64).
use erasure::montecarlo::orbits::{self, PlannedEncounter, draw_star};
use erasure::units;
use std::fmt::Write as _;

/// The smooth taper of `orbit::potential::Taper::Smooth`, at s in (0, 1).
fn taper(s: f64) -> f64 {
    erasure::orbit::potential::Taper::Smooth.factor(s, 1.0)
}

/// g(H): the share of a straight line's perpendicular impulse, (1 + x^2)^(-3/2) in x = t/tau,
/// kept by a switched window of half-width H tau (full within H/2): composite Simpson.
fn kept(h: f64) -> f64 {
    // 400 intervals: the share is read to ~1e-6, far below what is reported
    let n = 400;
    let dx = h / n as f64;
    let mut sum = 0.0;
    for i in 0..=n {
        let x = i as f64 * dx;
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let s = if x <= 0.5 * h {
            1.0
        } else if x >= h {
            0.0
        } else {
            taper((x - 0.5 * h) / (0.5 * h))
        };
        sum += w * s * (1.0 + x * x).powf(-1.5);
    }
    // the integrand is even: twice the half, over the whole line's 2
    sum * dx / 3.0
}

fn shortened(e: &PlannedEncounter, k: f64) -> bool {
    e.half_window < 2.0 * k * e.crossing_time()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| "scenarios/orbit_comparison.toml".into());
    let proxy_stars: u64 = args
        .get(2)
        .map_or(2000, |a| a.parse().expect("PROXY_STARS"));
    let orbit_stars: u64 = args.get(3).map_or(64, |a| a.parse().expect("ORBIT_STARS"));
    let scenario = erasure::scenario::load(Some(std::path::Path::new(&path))).unwrap();
    let spec = erasure::report::orbit_ensemble::spec(&scenario).unwrap();
    let k = spec.crossing_times;
    let whole = kept(2.0 * k);
    let r_res = spec.resonance.radius;
    let n_phi = spec.resonance.order.n_phi as f64;
    let kind = spec.population.profile.kind;
    let one_gyr = units::from_gyr(1.0);
    println!("scenario {path}, K = {k}, whole window keeps g(2K) = {whole:.6} of a kick");

    // The impulse proxy, at each lead-in (the draws do not depend on it: only each window's
    // length does)
    let gyr = units::to_gyr(spec.duration);
    for lead_in_gyr in [0.0, 0.5, 1.0, 2.0, 4.0, 8.0] {
        let mut with = spec.clone();
        with.lead_in = units::from_gyr(lead_in_gyr);
        let (mut all_1, mut lost_1, mut all_t, mut lost_t) = (0.0, 0.0, 0.0, 0.0);
        let (mut count_1, mut short_1, mut short_t, mut count_t) = (0u64, 0u64, 0u64, 0u64);
        for i in 0..proxy_stars {
            let (_, planned) = draw_star(&with, i);
            for e in &planned {
                let dv = kind.impulse(e.mass, e.scale_radius, &e.impact_vector, e.speed);
                let di = r_res * dv.y / n_phi;
                let g = if shortened(e, k) {
                    kept(e.half_window / e.crossing_time())
                } else {
                    whole
                };
                let (full, lost) = (
                    (whole * di).powi(2),
                    (whole * di).powi(2) - (g * di).powi(2),
                );
                all_t += full;
                lost_t += lost;
                count_t += 1;
                short_t += shortened(e, k) as u64;
                if e.encounter_time <= one_gyr {
                    all_1 += full;
                    lost_1 += lost;
                    count_1 += 1;
                    short_1 += shortened(e, k) as u64;
                }
            }
        }
        println!(
            "impulse proxy, lead-in {lead_in_gyr} Gyr, {proxy_stars} stars: first Gyr {short_1} \
             of {count_1} encounters shortened, {:.4} of sum (g Delta I)^2 lost; whole run \
             ({gyr} Gyr) {short_t} of {count_t}, {:.5} lost",
            lost_1 / all_1,
            lost_t / all_t
        );
    }

    // The orbits over the first Gyr, the same stars and draws at each lead-in
    let mut first = spec.clone();
    first.duration = one_gyr;
    first.stars = orbit_stars;
    let times = first.output_times();
    println!("orbits, {orbit_stars} stars over the first Gyr: <X^2> in (kpc km/s)^2 (+- stderr)");
    let mut reference = Vec::new();
    for lead_in_gyr in [2.0, 0.0, 1.0, 4.0] {
        first.lead_in = units::from_gyr(lead_in_gyr);
        let start = std::time::Instant::now();
        let stars = orbits::run(&first, None, &|| {}).unwrap().unwrap();
        let seconds = start.elapsed().as_secs_f64();
        let mut line = format!("  lead-in {lead_in_gyr} Gyr ({seconds:.0} s):");
        for j in 0..times.len() {
            let sq: Vec<f64> = stars.iter().map(|s| s.torque_sums[j].powi(2)).collect();
            let n = sq.len() as f64;
            let mean = sq.iter().sum::<f64>() / n;
            let var = sq.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            if reference.len() < times.len() {
                reference.push(mean);
            }
            let _ = write!(
                line,
                "  t = {:.2} Gyr: {mean:.4e} +- {:.1e} ({:.4} of lead-in 2)",
                units::to_gyr(times[j]),
                (var / n).sqrt(),
                mean / reference[j]
            );
        }
        println!("{line}");
    }
}
