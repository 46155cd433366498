//! Statistics that hold at any N, and the streaming reduction.
//!
//! - The reduction: the accumulator of a run is the same bits for 1, 2 and 3 threads, for any
//!   split of the stars into contiguous ranges merged in either order, for the collected-records
//!   path, and after a serde round trip; merges of missing, overlapping or foreign parts are
//!   refused.
//! - Clopper-Pearson: its coverage, computed exactly from the binomial law (no simulation), is at
//!   least 68.27% for every p of a grid, at N = 1 .. 1000; the Wald interval fails that test.
//! - Fisher's G2: unbiased for Gaussian samples at N = 24 with the quoted spread; the plug-in
//!   m4/m2^2 - 3 fails the same test. For heavy tails it is biased low and spreads beyond its
//!   quoted error (a diagnostic, as its docs say).
//! - The chi-squared interval of D: tail-miss rates by simulation on known laws at N = 24 and 1000;
//!   the symmetric value +- stderr fails the same test.
//!
//! Every simulation is seeded and takes well under a second.

use erasure::montecarlo::accumulate::{EnsembleAccumulator, MergeError};
use erasure::montecarlo::ensemble;
use erasure::montecarlo::statistics::{
    Counted, ONE_SIGMA_TAIL, PowerSums, clopper_pearson_ci68, excess_kurtosis, mean_square,
    mean_square_ci68,
};
use erasure::montecarlo::summary::{self, Predictions, RunSetup, summarise};
use erasure::report::run::setup;
use erasure::rng::{Pcg64, star_stream};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use statrs::distribution::{Binomial, Discrete};

// ---------------------------------------------------------------- the streaming reduction

/// The paper's printed bar (t_diff = 0.1 Gyr: about half the stars escape in 0.05 Gyr, so the
/// escape counts, single-kick escapes and largest-kick bins are exercised), subhaloes above
/// 1e8 M_sun (about 200 encounters per star): a run of 7 stars takes milliseconds.
fn small_setup() -> RunSetup {
    let text = r#"
seed = 99
[bar]
normalisation = "as_printed"
[subhaloes]
mass_min_msun = 1e8
[ensemble]
stars = 7
duration_gyr = 0.05
output_interval_myr = 10
"#;
    setup(&erasure::scenario::parse(text, "<test>").unwrap()).unwrap()
}

fn bits(acc: &EnsembleAccumulator) -> String {
    // the exact sums serialise their normalised limbs: equal strings <=> equal values and counts
    serde_json::to_string(acc).unwrap()
}

#[test]
fn the_accumulator_has_the_same_bits_for_any_threads_and_any_partition() {
    let s = small_setup();
    let p = Predictions::new(&s);
    let n = s.spec.stars;
    let whole = summary::run(&s, &p, 0..n, Some(1), &|| {}).unwrap();
    assert_eq!(whole.star_count(), n);
    assert!(
        whole.escaped > 0 && whole.escaped < n,
        "escapes {}: weak test",
        whole.escaped
    );
    for threads in [2, 3] {
        let other = summary::run(&s, &p, 0..n, Some(threads), &|| {}).unwrap();
        assert_eq!(bits(&whole), bits(&other), "{threads} threads");
    }
    // [0, a) + [a, N) for every a, merged both ways round, on different thread counts
    for a in 0..=n {
        let left = summary::run(&s, &p, 0..a, Some(2), &|| {}).unwrap();
        let right = summary::run(&s, &p, a..n, Some(3), &|| {}).unwrap();
        let mut lr = left.clone();
        lr.merge(&right).unwrap();
        let mut rl = right.clone();
        rl.merge(&left).unwrap();
        assert_eq!(bits(&whole), bits(&lr), "[0, {a}) + [{a}, {n})");
        assert_eq!(bits(&whole), bits(&rl), "[{a}, {n}) + [0, {a})");
    }
    // three parts, merged middle-first
    let parts: Vec<_> = [0..2, 2..5, 5..n]
        .into_iter()
        .map(|r| summary::run(&s, &p, r, Some(1), &|| {}).unwrap())
        .collect();
    let mut m = parts[1].clone();
    m.merge(&parts[2]).unwrap();
    m.merge(&parts[0]).unwrap();
    assert_eq!(bits(&whole), bits(&m));
    // so the summaries agree too (the JSON view of every number)
    let a = erasure::output::run_json::run_json(&summarise(&s, &p, &whole), 1, "".into());
    let b = erasure::output::run_json::run_json(&summarise(&s, &p, &m), 1, "".into());
    assert_eq!(a, b);
}

#[test]
fn streaming_records_and_per_star_paths_agree_and_serde_round_trips() {
    let s = small_setup();
    let p = Predictions::new(&s);
    let n = s.spec.stars;
    let streamed = summary::run(&s, &p, 0..n, Some(2), &|| {}).unwrap();
    let (with_rows, rows) = summary::run_with_stars(&s, &p, 0..n, Some(2), &|| {}).unwrap();
    assert_eq!(bits(&streamed), bits(&with_rows));
    assert_eq!(
        rows.iter().map(|r| r.index).collect::<Vec<_>>(),
        (0..n).collect::<Vec<_>>()
    );
    // the collect-then-reduce path gives the same accumulator
    let records = ensemble::run(&s.spec, &s.dynamics(), &s.sampler(), Some(2), &|| {}).unwrap();
    let from_records = EnsembleAccumulator::from_records(
        &records,
        &s.spec.output_times(),
        &streamed.mass_bin_edges,
        Some(p.free_series()),
    );
    assert_eq!(bits(&streamed), bits(&from_records));
    for (row, rec) in rows.iter().zip(&records) {
        assert_eq!(row.kick_sum.to_bits(), rec.last.kick_sum.to_bits());
        assert_eq!(row.escape_time, rec.last.escape_time);
    }
    // serde round trip: equal accumulator, equal summary
    let back: EnsembleAccumulator = serde_json::from_str(&bits(&streamed)).unwrap();
    assert_eq!(back, streamed);
    let a = erasure::output::run_json::run_json(&summarise(&s, &p, &streamed), 1, "".into());
    let b = erasure::output::run_json::run_json(&summarise(&s, &p, &back), 1, "".into());
    assert_eq!(a, b);
}

#[test]
fn merges_of_missing_overlapping_or_foreign_parts_are_refused() {
    let s = small_setup();
    let p = Predictions::new(&s);
    let a = summary::run(&s, &p, 0..2, Some(1), &|| {}).unwrap();
    let gap = summary::run(&s, &p, 3..5, Some(1), &|| {}).unwrap();
    let overlap = summary::run(&s, &p, 1..4, Some(1), &|| {}).unwrap();
    assert!(matches!(
        a.clone().merge(&gap),
        Err(MergeError::NotAdjacent { .. })
    ));
    assert!(matches!(
        a.clone().merge(&overlap),
        Err(MergeError::NotAdjacent { .. })
    ));
    assert!(matches!(
        a.clone().merge(&a),
        Err(MergeError::NotAdjacent { .. })
    ));
    // another duration: other output times
    let mut longer = s.clone();
    longer.spec.duration *= 2.0;
    let pl = Predictions::new(&longer);
    let foreign = summary::run(&longer, &pl, 2..4, Some(1), &|| {}).unwrap();
    assert!(matches!(
        a.clone().merge(&foreign),
        Err(MergeError::Incompatible { .. })
    ));
    // another D in the free series (e.g. another scenario): refused
    let mut b = summary::run(&s, &p, 2..4, Some(1), &|| {}).unwrap();
    b.free_series.as_mut().unwrap().diffusion *= 1.5;
    assert!(matches!(
        a.clone().merge(&b),
        Err(MergeError::Incompatible { .. })
    ));
}

// ---------------------------------------------------------------- Clopper-Pearson

/// The exact coverage of an interval rule at p: sum over k of Binomial(k; N, p) [p in CI(k)].
fn coverage(n: u64, p: f64, ci: &[(f64, f64)]) -> f64 {
    let b = Binomial::new(p, n).unwrap();
    (0..=n)
        .filter(|&k| ci[k as usize].0 <= p && p <= ci[k as usize].1)
        .map(|k| b.pmf(k))
        .sum()
}

#[test]
fn clopper_pearson_covers_at_least_68_percent_for_every_p_and_wald_does_not() {
    // The coverage is a sum of binomial probabilities, computed, not simulated: the only
    // tolerance is rounding (1e-9). The grid has 400 values of p from 1e-4 to 1 - 1e-4 (dense
    // near the edges, where one-sided failures live). Control: the Wald interval p^ +- stderr
    // (empty at 0/N) must fail, with a minimum coverage below 0.5 at every N.
    let nominal = 1.0 - 2.0 * ONE_SIGMA_TAIL;
    let grid: Vec<f64> = (0..400)
        .map(|i| {
            let u = (i as f64 + 0.5) / 400.0;
            // denser near 0 and 1
            let v = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
            v.clamp(1e-4, 1.0 - 1e-4)
        })
        .collect();
    for n in [1u64, 2, 5, 24, 100, 1000] {
        let cp: Vec<(f64, f64)> = (0..=n)
            .map(|k| {
                let i = clopper_pearson_ci68(k, n, Counted::Stars).unwrap();
                assert!(i.hi > i.lo, "empty at {k}/{n}");
                (i.lo, i.hi)
            })
            .collect();
        let wald: Vec<(f64, f64)> = (0..=n)
            .map(|k| {
                let p = k as f64 / n as f64;
                let se = (p * (1.0 - p) / n as f64).sqrt();
                (p - se, p + se)
            })
            .collect();
        let (mut worst_cp, mut worst_wald, mut mean_cp) = (1.0f64, 1.0f64, 0.0);
        for &p in &grid {
            let c = coverage(n, p, &cp);
            worst_cp = worst_cp.min(c);
            mean_cp += c / grid.len() as f64;
            worst_wald = worst_wald.min(coverage(n, p, &wald));
        }
        eprintln!(
            "N = {n}: Clopper-Pearson coverage min {worst_cp:.4}, mean {mean_cp:.4}; Wald min {worst_wald:.4}"
        );
        assert!(
            worst_cp >= nominal - 1e-9,
            "N = {n}: CP coverage {worst_cp}"
        );
        assert!(
            worst_wald < 0.5,
            "N = {n}: the control passed ({worst_wald})"
        );
    }
}

// ---------------------------------------------------------------- Fisher's G2

#[test]
fn g2_is_unbiased_for_gaussian_samples_with_the_quoted_spread() {
    // 20000 Gaussian samples of N = 24. Its mean must be 0 within 5 sd(G2)/sqrt(trials), sd(G2)
    // the quoted normal-theory error (0.918 at N = 24). The sample sd must match it within 5 times
    // its own standard error, sd sqrt((kurt_G2 + 2) / (4 trials)), kurt_G2 measured from the
    // same trials. Control: the plug-in m4/m2^2 - 3 has mean -6/(N + 1) = -0.24, about 40 of
    // these standard errors off, and must be rejected by the same bound.
    let (n, trials) = (24usize, 20000usize);
    let mut rng = star_stream(11, 0);
    let mut g2 = Vec::with_capacity(trials);
    let mut plug_in = Vec::with_capacity(trials);
    let mut quoted = 0.0;
    for _ in 0..trials {
        let x: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
        let mut p = PowerSums::new();
        x.iter().for_each(|&v| p.add(v));
        let g = excess_kurtosis(&p).unwrap();
        quoted = g.stderr.unwrap();
        g2.push(g.value);
        let m = x.iter().sum::<f64>() / n as f64;
        let m2 = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n as f64;
        let m4 = x.iter().map(|v| (v - m).powi(4)).sum::<f64>() / n as f64;
        plug_in.push(m4 / (m2 * m2) - 3.0);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mg, mp) = (mean(&g2), mean(&plug_in));
    let bound = 5.0 * quoted / (trials as f64).sqrt();
    eprintln!("G2 mean {mg:.4}, plug-in mean {mp:.4}, bound {bound:.4}, quoted sd {quoted:.4}");
    assert!(mg.abs() < bound, "G2 mean {mg}");
    assert!(mp.abs() > bound, "the control passed: plug-in mean {mp}");
    let var = g2.iter().map(|g| (g - mg).powi(2)).sum::<f64>() / (trials - 1) as f64;
    let sd = var.sqrt();
    let k = g2.iter().map(|g| (g - mg).powi(4)).sum::<f64>() / trials as f64 / (var * var) - 3.0;
    let sd_err = sd * ((k + 2.0) / (4.0 * trials as f64)).sqrt();
    eprintln!("G2 sd {sd:.4} +- {sd_err:.4} (its kurtosis {k:.1}) vs quoted {quoted:.4}");
    assert!(
        (sd - quoted).abs() < 5.0 * sd_err,
        "sd {sd} vs quoted {quoted}"
    );
}

// ---------------------------------------------------------------- the interval of D

type Law = fn(&mut Pcg64) -> f64;

fn gaussian(rng: &mut Pcg64) -> f64 {
    StandardNormal.sample(rng)
}

/// Student's t with 5 degrees of freedom: E x^2 = 5/3, excess kurtosis 6.
fn student5(rng: &mut Pcg64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    let chi2: f64 = (0..5)
        .map(|_| {
            let g: f64 = StandardNormal.sample(rng);
            g * g
        })
        .sum();
    z / (chi2 / 5.0).sqrt()
}

/// A Gaussian scale mixture, sigma^2 = 20 with probability 0.05 and 1 otherwise (a rare strong
/// component, like the top mass decade): E x^2 = 1.95, excess kurtosis 13.5.
fn rare_component(rng: &mut Pcg64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    if rng.random::<f64>() < 0.05 {
        20f64.sqrt() * z
    } else {
        z
    }
}

/// (truth < lo, truth > hi) rates for the chi-squared interval and for value +- stderr, over
/// `trials` samples of `n` draws of `law`, whose E x^2 is `truth`.
fn miss_rates(n: usize, trials: usize, seed: u64, law: Law, truth: f64) -> [(f64, f64); 2] {
    let mut rng = star_stream(seed, 0);
    let mut counts = [[0u32; 2]; 2];
    for _ in 0..trials {
        let mut p = PowerSums::new();
        for _ in 0..n {
            p.add(law(&mut rng));
        }
        let ci = mean_square_ci68(&p).unwrap();
        let e = mean_square(&p).unwrap();
        let se = e.stderr.unwrap();
        counts[0][0] += (truth < ci.lo) as u32;
        counts[0][1] += (truth > ci.hi) as u32;
        counts[1][0] += (truth < e.value - se) as u32;
        counts[1][1] += (truth > e.value + se) as u32;
    }
    let f = |k: u32| k as f64 / trials as f64;
    [
        (f(counts[0][0]), f(counts[0][1])),
        (f(counts[1][0]), f(counts[1][1])),
    ]
}

/// Each tail's miss rate must be at most the nominal 0.1587 plus 5 binomial standard errors of
/// the trials, and at least 0.1587 - 0.03: for a Gaussian the interval with nu = N exactly has
/// tails of 0.1587; estimating nu (capped at N) can only widen it, which the measured tails of
/// 0.147-0.152 (coverage 0.70) show, and 0.03 bounds that conservatism.
fn tails_are_nominal(tails: (f64, f64), trials: usize) -> bool {
    let se = (ONE_SIGMA_TAIL * (1.0 - ONE_SIGMA_TAIL) / trials as f64).sqrt();
    let ok = |t: f64| t <= ONE_SIGMA_TAIL + 5.0 * se && t >= ONE_SIGMA_TAIL - 0.03;
    ok(tails.0) && ok(tails.1)
}

#[test]
fn d_interval_has_nominal_tails_for_gaussian_kick_sums_at_24_and_1000_stars() {
    // Control: the symmetric value +- stderr at N = 24 misses above 24% of the time (the
    // chi-squared skew: a low estimate comes with a low stderr) and must fail the same check.
    for (n, trials) in [(24usize, 20000usize), (1000, 2000)] {
        let [chi, sym] = miss_rates(n, trials, 7, gaussian, 1.0);
        eprintln!("Gaussian, N = {n}: chi-squared tails {chi:?}, symmetric {sym:?}");
        assert!(tails_are_nominal(chi, trials), "N = {n}: {chi:?}");
        if n == 24 {
            assert!(
                !tails_are_nominal(sym, trials),
                "the control passed: {sym:?}"
            );
        }
    }
}

#[test]
fn d_interval_for_heavy_tailed_kick_sums_is_nominal_at_1000_and_documented_at_24() {
    // Student t5 (kappa = 6) and a rare strong component (kappa = 13.5).
    // N = 1000: the effective degrees of freedom are estimated well, so both tails must pass the
    // nominal check (measured 0.14-0.19 at 2000 trials, whose 5 sigma is 0.041).
    // N = 24: no interval built from the sample alone can cover a component the sample has not
    // seen (with probability 0.95^24 = 0.29 the rare component is absent), and the sample's
    // kurtosis is biased low, so the interval under-covers; measured coverage (seed 7, 20000
    // trials): t5 0.589, rare component 0.352 (upper misses 0.255 and 0.475). The test pins the
    // improvement over the symmetric interval, whose upper misses are 0.349 and 0.545: the
    // chi-squared interval must miss above less often by more than 5 binomial standard errors
    // of the difference, and miss below no more than nominal + 0.03.
    for (law, truth, name) in [
        (student5 as Law, 5.0 / 3.0, "t5"),
        (rare_component as Law, 1.95, "rare component"),
    ] {
        let [chi, _] = miss_rates(1000, 2000, 7, law, truth);
        eprintln!("{name}, N = 1000: chi-squared tails {chi:?}");
        assert!(tails_are_nominal(chi, 2000), "{name} N = 1000: {chi:?}");
        let trials = 20000;
        let [chi, sym] = miss_rates(24, trials, 7, law, truth);
        eprintln!("{name}, N = 24: chi-squared tails {chi:?}, symmetric {sym:?}");
        let se_diff = (2.0 * 0.25 / trials as f64).sqrt();
        assert!(sym.1 - chi.1 > 5.0 * se_diff, "{name}: {chi:?} vs {sym:?}");
        assert!(chi.0 < ONE_SIGMA_TAIL + 0.03, "{name}: {chi:?}");
    }
}

#[test]
fn g2_is_only_a_diagnostic_for_heavy_tails_biased_low_with_a_larger_spread() {
    // For Student t5 (kappa = 6) and the rare component (kappa = 13.5), G2 is biased low and
    // spreads far more than the Gaussian-sample error it quotes: so the quoted error is a yardstick
    // for "is this bin Gaussian?", not an error bar on kappa. Established here, so the docs can say
    // it: mean G2 below kappa by more than 5 standard errors of the mean, and its spread above twice
    // the quoted error, at N = 24 (20000 trials) and N = 1000 (1000 trials).
    for (law, kappa, name) in [
        (student5 as Law, 6.0, "t5"),
        (rare_component as Law, 13.5, "rare component"),
    ] {
        for (n, trials) in [(24usize, 20000usize), (1000, 1000)] {
            let mut rng = star_stream(13, 0);
            let mut g2 = Vec::with_capacity(trials);
            let mut quoted = 0.0;
            for _ in 0..trials {
                let mut p = PowerSums::new();
                for _ in 0..n {
                    p.add(law(&mut rng));
                }
                let g = excess_kurtosis(&p).unwrap();
                quoted = g.stderr.unwrap();
                g2.push(g.value);
            }
            let mean = g2.iter().sum::<f64>() / trials as f64;
            let sd =
                (g2.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / (trials - 1) as f64).sqrt();
            eprintln!(
                "{name} (kappa {kappa}), N = {n}: G2 mean {mean:.2}, sd {sd:.2}, quoted {quoted:.3}"
            );
            // t5 has E x^8 = infinity: at N = 1000 (where G2 can reach ~N) G2 has no finite
            // variance, so a 5-sigma bound on its mean means nothing; its spread is still checked
            if !(name == "t5" && n == 1000) {
                assert!(
                    mean < kappa - 5.0 * sd / (trials as f64).sqrt(),
                    "{name} N = {n}: {mean}"
                );
            }
            assert!(
                sd > 2.0 * quoted,
                "{name} N = {n}: sd {sd} vs quoted {quoted}"
            );
        }
    }
}
