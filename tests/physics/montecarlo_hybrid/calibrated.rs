//! 4. The calibrated response (`[subhaloes] response = "calibrated"`, fixed-centre kicks).

use super::ensembles::{agrees, check, compare_runs};
use super::split::{assert_monotone, boundaries, largest_weak_kick};
use super::strong::check_strong_sampler;
use super::*;

/// The shipped table of the fiducial host (the analytic bar), used here as data for every
/// population.
fn shipped_table() -> ResponseTable {
    erasure::scenario::response_table::shipped("data/kick_response_analytic.json")
        .expect("the shipped response table")
        .table
        .clone()
}

/// The calibrated exact sampler and split of the fiducial population at L = 0.05 Delta I_half,
/// Plummer and Hernquist, and the uncalibrated split of the same kicks (the control).
fn calibrated_boundaries() -> Vec<(String, ExactSampler, WeakBoundary, WeakBoundary, f64)> {
    let table = shipped_table();
    let envelope = table.envelope(KickFrame::FixedCentre);
    boundaries()
        .into_iter()
        .filter(|(_, exact, _, _)| exact.kick == KickFrame::FixedCentre)
        .map(|(name, exact, impulse, limit)| {
            let calibrated = impulse.clone().with_response_envelope(envelope.clone());
            let exact = exact.with_response(table.clone());
            (
                format!("{name} calibrated"),
                exact,
                calibrated,
                impulse,
                limit,
            )
        })
        .collect()
}

#[test]
fn calibrated_weak_encounters_are_bounded_by_the_kick_limit() {
    // The calibrated kicks sqrt(R) Delta I, drawn by the exact sampler's own code, against the
    // split with the response envelope (`largest_weak_kick`: 3.2e5 random encounters per
    // profile): none beyond L; the controls (the same split 40% too small, and the impulse's
    // split, which ignores R up to tens inside the cores of massive subhaloes) let kicks above L
    // through. (The envelope takes the largest R over every larger b node, so on the 24-node
    // table a split only 20% too small still kept every sampled kick below L: 0.97 L.)
    for (name, exact, calibrated, impulse, limit) in calibrated_boundaries() {
        let worst = largest_weak_kick(&exact, &calibrated, limit, 1.0);
        let shrunk = largest_weak_kick(&exact, &calibrated, limit, 0.6);
        let uncalibrated = largest_weak_kick(&exact, &impulse, limit, 1.0);
        eprintln!(
            "{name}: largest weak kick {worst:.4} L; controls: split x 0.6 {shrunk:.3} L, \
             impulse split {uncalibrated:.3} L"
        );
        assert!(worst <= 1.0 + 1e-9, "{name}: a weak kick of {worst} L");
        // the envelope bounds R over all speeds and lighter masses, yet random geometries still
        // come within 9% of L (measured 0.918 L Plummer, 0.917 L Hernquist): not vacuous
        assert!(worst > 0.8, "{name}: largest weak kick only {worst} L");
        assert!(
            shrunk > 1.0,
            "{name}: control (x 0.6) not detected ({shrunk} L)"
        );
        assert!(
            uncalibrated > 1.0,
            "{name}: control (impulse split) not detected ({uncalibrated} L)"
        );
    }
}

#[test]
fn calibrated_weak_boundary_is_monotone_in_mass_and_speed() {
    // the strong sampler's table needs it with the envelope too; the grid straddles the table's
    // mass nodes (1e8, 1e9, 1e10 M_sun)
    for (name, _, b, _, _) in calibrated_boundaries() {
        assert_monotone(&name, &b);
    }
}

#[test]
fn calibrated_weak_diffusion_matches_a_monte_carlo_of_the_weak_encounters() {
    // As `weak_diffusion_matches_a_monte_carlo_of_the_weak_encounters`, with the calibrated
    // kicks: D_weak of a decade = (Gamma_decade / 2) E[R Delta I^2 ; weak] from exact draws of
    // the decade alone, against the calibrated quadrature (`per_mass_calibrated`: R and R^2
    // against the speed hats), for the two top decades (inside the table's mass range, where R
    // differs most from 1) at two limits. N = 2e6 per decade (8 streams of 2.5e5, summed in
    // order): the weak kicks are bounded by L, so the sample variance gives the error (0.8-2.3%
    // here); at 4e5 the lower decade at limit 0.25 fell 2.8 sigma low, the heavy tail's skew
    // (3.2e7 draws: 0.4 sigma). The impulse's D_weak of the same decade is rejected (the test
    // can fail).
    let (res, fid) = fiducial();
    let table = shipped_table();
    let kick = KickFrame::FixedCentre;
    for limit in [0.05, 0.25] {
        let step = res.libration_period() / 256.0;
        let hybrid = HybridSampler::with_response(&res, &fid, kick, limit, step, Some(&table));
        let built;
        let impulse = if limit == 0.05 {
            fiducial_hybrid(kick)
        } else {
            built = HybridSampler::new(&res, &fid, kick, limit, step);
            &built
        };
        let weak = hybrid.weak_diffusion();
        let weak_impulse = impulse.weak_diffusion();
        let edges = hybrid.mass_bin_edges().to_vec();
        for i in [3usize, 4] {
            let mut pop = fid;
            pop.mass_function.mass_min = edges[i];
            pop.mass_function.mass_max = edges[i + 1];
            let exact = ExactSampler::new(&res, &pop, kick).with_response(table.clone());
            let b = hybrid.boundary();
            let (streams, per_stream) = (8u64, 250_000u64);
            let n = streams * per_stream;
            let sums: Vec<(f64, f64)> = (0..streams)
                .into_par_iter()
                .map(|c| {
                    let mut rng = star_stream(23, 8 * i as u64 + c);
                    let (mut s2, mut s4) = (0.0, 0.0);
                    for _ in 0..per_stream {
                        let e = exact.sample(&mut rng);
                        if e.impact_parameter > b.radius(e.mass, e.speed) {
                            let q = e.delta_i * e.delta_i;
                            s2 += q;
                            s4 += q * q;
                        }
                    }
                    (s2, s4)
                })
                .collect();
            let s2: f64 = sums.iter().map(|s| s.0).sum();
            let s4: f64 = sums.iter().map(|s| s.1).sum();
            let (m2, m4) = (s2 / n as f64, s4 / n as f64);
            let d_mc = 0.5 * exact.rate() * m2;
            let se = 0.5 * exact.rate() * ((m4 - m2 * m2) / n as f64).sqrt();
            eprintln!(
                "limit {limit}, decade {:e}: D_weak calibrated quadrature {:.4e}, Monte Carlo \
                 {:.4e} +- {:.1e} ({:.1}%); impulse quadrature {:.4e}",
                edges[i],
                weak[i],
                d_mc,
                se,
                100.0 * se / d_mc,
                weak_impulse[i]
            );
            assert!(
                (d_mc - weak[i]).abs() < K_SIGMA * se,
                "limit {limit}, decade {:e}: quadrature {} vs Monte Carlo {d_mc} +- {se}",
                edges[i],
                weak[i]
            );
            assert!(
                (d_mc - weak_impulse[i]).abs() > K_SIGMA * se,
                "limit {limit}, decade {:e}: the impulse's D_weak {} is not rejected",
                edges[i],
                weak_impulse[i]
            );
        }
        // the decades' totals are the calibrated D_II
        let total = erasure::units::per_gyr_to_per_time_unit(
            hybrid.diagnostics().d_total_kpc2_km2_s2_per_gyr,
        );
        let d_cal = calibrated_diffusion_coefficient(&res, &fid, &table, KickFrame::FixedCentre);
        assert!(
            (total / d_cal - 1.0).abs() < 1e-5,
            "limit {limit}: total {total} vs calibrated D {d_cal}"
        );
    }
}

#[test]
fn calibrated_strong_sampler_draws_the_exact_strong_encounters() {
    // As `strong_sampler_draws_the_exact_strong_encounters` with the calibrated kicks (the
    // strong encounters must be the calibrated exact sampler's, sqrt(R) included): KS on M, u, b
    // and Delta I, and the strong rate against the exact strong fraction and the quadrature.
    let (res, fid) = fiducial();
    let table = shipped_table();
    let mut pop = fid;
    pop.mass_function.mass_min = 1e8;
    let kick = KickFrame::FixedCentre;
    let exact = ExactSampler::new(&res, &pop, kick).with_response(table.clone());
    let step = res.libration_period() / 256.0;
    let hybrid = HybridSampler::with_response(&res, &pop, kick, 0.05, step, Some(&table));
    check_strong_sampler("calibrated Plummer FixedCentre", &exact, &hybrid);
    // control: the impulse's strong sampler on the same split draws other kicks
    let mut rng = star_stream(12, 0);
    let impulse = ExactSampler::new(&res, &pop, kick);
    let b = hybrid.boundary();
    let (mut cal, mut imp) = (Vec::new(), Vec::new());
    while cal.len() < 40_000 {
        if let Some(e) = hybrid.next_event(&mut rng) {
            cal.push(e.delta_i);
        }
    }
    let mut rng = star_stream(13, 0);
    while imp.len() < 40_000 {
        let e = impulse.sample(&mut rng);
        if e.impact_parameter <= b.radius(e.mass, e.speed) {
            imp.push(e.delta_i);
        }
    }
    let p = ks_two_sample_p(&cal, &imp);
    eprintln!("control: impulse strong kicks against the calibrated, KS p = {p:.2e}");
    assert!(
        p < P_MIN,
        "control: the impulse's strong kicks pass (KS p = {p:e})"
    );
}

/// The calibrated reduced ensemble scenario: as [`reduced`] for fixed-centre kicks, with the bar
/// weaker by 200 (not 25) in epsilon, so that the calibrated D (0.112 of the impulse's for this
/// population) gives about the same D t / Delta I_half^2 in 1 Gyr (0.112 x 200/25 = 0.90 times
/// the impulse case's): escapes stay common, and the bad setting is rejected at |z| ~ 12.
fn reduced_calibrated() -> (Resonance, SubhaloPopulation, f64) {
    let (mut res, mut pop) = fiducial();
    res.epsilon /= 200.0;
    pop.mass_function.mass_min = 1e8;
    (res, pop, erasure::units::from_gyr(1.0))
}

/// [`compare_runs`] of the calibrated reduced scenario in `mode`: the calibrated exact sampler
/// against the calibrated hybrid at `limits`, and, if `control`, the impulse's hybrid at the
/// first limit (returned last, with the limit negated).
fn calibrated_case(
    mode: Mode,
    seed: u64,
    limits: &[f64],
    control: bool,
) -> Vec<(f64, (f64, f64, String))> {
    let (res, pop, duration) = reduced_calibrated();
    let table = shipped_table();
    let dyn_ = dynamics(&res, mode);
    let d = calibrated_diffusion_coefficient(&res, &pop, &table, KickFrame::FixedCentre);
    let kick = KickFrame::FixedCentre;
    let exact = ExactSampler::new(&res, &pop, kick).with_response(table.clone());
    let hybrid = |limit: f64| {
        if limit < 0.0 {
            HybridSampler::new(&res, &pop, kick, -limit, dyn_.max_step)
        } else {
            HybridSampler::with_response(&res, &pop, kick, limit, dyn_.max_step, Some(&table))
        }
    };
    let mut all = limits.to_vec();
    if control {
        all.push(-limits[0]);
    }
    compare_runs(&exact, &hybrid, &dyn_, d, duration, seed, &all, STARS)
}

/// [`check`] with the impulse's hybrid (a negative limit) as a second bad setting.
fn check_calibrated(cases: &[(f64, (f64, f64, String))], what: &str) {
    for (limit, c) in cases {
        if *limit < 0.0 {
            eprintln!("{what}, impulse hybrid at limit {}: {}", -limit, c.2);
            assert!(
                !agrees(c),
                "{what}: the impulse's hybrid (limit {}) was not detected: {}",
                -limit,
                c.2
            );
        }
    }
    let calibrated: Vec<_> = cases.iter().filter(|c| c.0 > 0.0).cloned().collect();
    check(&calibrated, what);
}

#[test]
fn calibrated_hybrid_equals_exact_pendulum() {
    check_calibrated(
        &calibrated_case(Mode::Pendulum, 41, &[0.05, 0.25, 1e3], true),
        "calibrated, pendulum, seed 41",
    );
}

#[test]
fn calibrated_hybrid_equals_exact_free() {
    check_calibrated(
        &calibrated_case(Mode::Free, 42, &[0.1, 0.25, 1e3], false),
        "calibrated, free, seed 42",
    );
}
