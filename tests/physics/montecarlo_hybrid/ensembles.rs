//! 3. Whole ensembles: exact and hybrid runs of the same scenario agree, a bad setting does not.

use super::*;
use std::sync::Mutex;

/// What the comparison reads from a run: X, escaped flags per output time, untrapped at the end.
struct Outcome {
    times: Vec<f64>,
    kick_sums: Vec<f64>,
    escaped: Vec<Vec<bool>>,
    untrapped: Vec<bool>,
}

fn run<S: EncounterSampler + Sync>(
    sampler: &S,
    dynamics: &StarDynamics,
    seed: u64,
    stars: u64,
    duration: f64,
) -> Outcome {
    let times: Vec<f64> = (1..=4).map(|k| duration * k as f64 / 4.0).collect();
    let per_star: Vec<(f64, Vec<bool>, bool)> = (0..stars)
        .into_par_iter()
        .map(|i| {
            let mut s = StarState::new(seed, i, Initial::Centre, dynamics, sampler);
            let mut esc = Vec::new();
            for &t in &times {
                s.advance_to(t, dynamics, sampler);
                esc.push(s.escaped);
            }
            (s.kick_sum, esc, s.untrapped)
        })
        .collect();
    Outcome {
        times,
        kick_sums: per_star.iter().map(|p| p.0).collect(),
        escaped: (0..4)
            .map(|k| per_star.iter().map(|p| p.1[k]).collect())
            .collect(),
        untrapped: per_star.iter().map(|p| p.2).collect(),
    }
}

fn two_proportion_z(a: &[bool], b: &[bool]) -> f64 {
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let p1 = a.iter().filter(|&&x| x).count() as f64 / n1;
    let p2 = b.iter().filter(|&&x| x).count() as f64 / n2;
    let p = (p1 * n1 + p2 * n2) / (n1 + n2);
    let se = (p * (1.0 - p) * (1.0 / n1 + 1.0 / n2)).sqrt();
    if se == 0.0 { 0.0 } else { (p1 - p2) / se }
}

/// mean and standard error of `values`
fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let m = values.iter().sum::<f64>() / n;
    let v = values.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

/// The comparison of two runs: the largest |z| over the statistics and the KS p-value of X.
/// Statistics: the escaped fraction at 4 times; the untrapped fraction at the end (pendulum);
/// P(|X| > c sqrt(2 D t)) for c = 0.5, 1, 2 (D the analytic D of the population, only a scale);
/// D_measured = <X^2>/(2t) and Delta I_rms = sqrt(<X^2>) (delta method), with standard errors
/// from the spread of X^2 over stars. The heavy tail makes the last two errors unreliable
/// (usually too small, docs/design.md 2.5): they are kept as the direct measures of the diffusion, at
/// k = 5, and the tail probabilities and the KS test carry the distributional comparison.
fn compare(a: &Outcome, b: &Outcome, d: f64, pendulum: bool) -> (f64, f64, String) {
    let mut z: Vec<(String, f64)> = Vec::new();
    for k in 0..4 {
        z.push((
            format!("escaped@{k}"),
            two_proportion_z(&a.escaped[k], &b.escaped[k]),
        ));
    }
    if pendulum {
        z.push((
            "untrapped".into(),
            two_proportion_z(&a.untrapped, &b.untrapped),
        ));
    }
    let t = a.times[3];
    let scale = (2.0 * d * t).sqrt();
    for c in [0.5, 1.0, 2.0] {
        let fa: Vec<bool> = a.kick_sums.iter().map(|x| x.abs() > c * scale).collect();
        let fb: Vec<bool> = b.kick_sums.iter().map(|x| x.abs() > c * scale).collect();
        z.push((format!("P(|X|>{c})"), two_proportion_z(&fa, &fb)));
    }
    let sq = |o: &Outcome| o.kick_sums.iter().map(|x| x * x).collect::<Vec<f64>>();
    let (ma, sa) = mean_se(&sq(a));
    let (mb, sb) = mean_se(&sq(b));
    z.push((
        "D_measured".into(),
        (ma - mb) / (2.0 * t) / ((sa * sa + sb * sb).sqrt() / (2.0 * t)),
    ));
    let (ra, rb) = (ma.sqrt(), mb.sqrt());
    let (era, erb) = (sa / (2.0 * ra), sb / (2.0 * rb));
    z.push(("dI_rms".into(), (ra - rb) / (era * era + erb * erb).sqrt()));
    let worst = z.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max);
    let p = ks_two_sample_p(&a.kick_sums, &b.kick_sums);
    let text = z
        .iter()
        .map(|(n, v)| format!("{n} {v:+.2}"))
        .collect::<Vec<_>>()
        .join(", ");
    (worst, p, format!("{text}; KS p {p:.2e}"))
}

pub(super) fn agrees(c: &(f64, f64, String)) -> bool {
    c.0 < K_SIGMA && c.1 > P_MIN
}

/// One exact run and hybrid runs at `limits`, compared; returns the comparisons.
fn ensemble_case(
    kick: KickFrame,
    mode: Mode,
    seed: u64,
    limits: &[f64],
) -> Vec<(f64, (f64, f64, String))> {
    ensemble_case_with_stars(kick, mode, seed, limits, STARS)
}

/// [`ensemble_case`] with `stars` stars per run.
fn ensemble_case_with_stars(
    kick: KickFrame,
    mode: Mode,
    seed: u64,
    limits: &[f64],
    stars: u64,
) -> Vec<(f64, (f64, f64, String))> {
    let (res, pop, duration) = reduced(kick);
    let dyn_ = dynamics(&res, mode);
    let d = match kick {
        KickFrame::FixedCentre => diffusion::diffusion_coefficient(&res, &pop, 1e10),
        KickFrame::GalacticCentre => erasure::diffusion::tidal::diffusion_coefficient(
            &res,
            &pop,
            true,
            &erasure::diffusion::tidal::TidalQuadrature::STANDARD,
        ),
    };
    let exact = ExactSampler::new(&res, &pop, kick);
    let hybrid = |limit| reduced_hybrid(kick, limit, dyn_.max_step);
    compare_runs(&exact, &hybrid, &dyn_, d, duration, seed, limits, stars)
}

/// The hybrid sampler of the reduced scenario of `kick` at `limit`, built once per (kick, limit,
/// step) and cloned: both tidal cases run L = 0.1 (as do three fixed-centre ones), and building
/// a tidal sampler (its weak quadrature) takes seconds.
fn reduced_hybrid(kick: KickFrame, limit: f64, max_step: f64) -> HybridSampler {
    type Key = (KickFrame, u64, u64);
    static BUILT: Mutex<Vec<(Key, HybridSampler)>> = Mutex::new(Vec::new());
    let key = (kick, limit.to_bits(), max_step.to_bits());
    if let Some((_, h)) = BUILT.lock().unwrap().iter().find(|(k, _)| *k == key) {
        return h.clone();
    }
    let (res, pop, _) = reduced(kick);
    let h = HybridSampler::new(&res, &pop, kick, limit, max_step);
    BUILT.lock().unwrap().push((key, h.clone()));
    h
}

/// The exact run of `exact` and the runs of `hybrid(limit)` at `limits` (seeds `seed` and
/// `seed` + 1000), compared.
#[allow(clippy::too_many_arguments)]
pub(super) fn compare_runs(
    exact: &ExactSampler,
    hybrid: &dyn Fn(f64) -> HybridSampler,
    dyn_: &StarDynamics,
    d: f64,
    duration: f64,
    seed: u64,
    limits: &[f64],
    stars: u64,
) -> Vec<(f64, (f64, f64, String))> {
    let a = run(exact, dyn_, seed, stars, duration);
    limits
        .iter()
        .map(|&limit| {
            let b = run(&hybrid(limit), dyn_, seed + 1000, stars, duration);
            (limit, compare(&a, &b, d, dyn_.mode == Mode::Pendulum))
        })
        .collect()
}

pub(super) fn check(cases: &[(f64, (f64, f64, String))], what: &str) {
    for (limit, c) in cases {
        eprintln!("{what}, limit {limit}: {}", c.2);
        if *limit > 1.0 {
            assert!(
                !agrees(c),
                "{what}: the bad setting (limit {limit}) was not detected: {}",
                c.2
            );
        } else {
            assert!(agrees(c), "{what}, limit {limit}: {}", c.2);
        }
    }
}

#[test]
fn hybrid_equals_exact_fixed_centre_pendulum() {
    check(
        &ensemble_case(
            KickFrame::FixedCentre,
            Mode::Pendulum,
            1,
            &[0.05, 0.1, 0.25, 1e3],
        ),
        "fixed centre, pendulum, seed 1",
    );
    check(
        &ensemble_case(KickFrame::FixedCentre, Mode::Pendulum, 2, &[0.1]),
        "fixed centre, pendulum, seed 2",
    );
}

#[test]
fn hybrid_equals_exact_fixed_centre_free() {
    check(
        &ensemble_case(KickFrame::FixedCentre, Mode::Free, 3, &[0.1, 1e3]),
        "fixed centre, free, seed 3",
    );
}

#[test]
fn hybrid_equals_exact_tidal_pendulum() {
    check(
        &ensemble_case(
            KickFrame::GalacticCentre,
            Mode::Pendulum,
            4,
            &[0.05, 0.1, 0.25],
        ),
        "tidal, pendulum, seed 4",
    );
}

#[test]
fn hybrid_equals_exact_tidal_free() {
    // The tidal control has less power than the fixed-centre ones: at 5000 stars its largest
    // |z| was 3.4-4.5 over five seeds (the escaped fractions at the first and last times, of
    // opposite signs), below k = 5. Four times the stars doubles the expected z (~7-9).
    check(
        &ensemble_case_with_stars(
            KickFrame::GalacticCentre,
            Mode::Free,
            5,
            &[0.1, 1e3],
            4 * STARS,
        ),
        "tidal, free, seed 5, 20000 stars",
    );
}

#[test]
fn brownian_bridge_makes_coarse_weak_steps_exact_in_free_mode() {
    // With a limit of 1e3 Delta I_half every encounter is weak: the free-mode walk is Brownian
    // with D = D_weak, whose escaped fraction between walls at +-Delta I_half is exactly
    // 1 - S_free(D, Delta I_half, t) (the series of `diffusion::free_diffusion_survival`),
    // whatever the step, if the crossings within a step are counted. Steps of 100 Myr give
    // sqrt(2 D dt) = 0.33 Delta I_half here, so discrete monitoring alone would shift the walls
    // out by 0.58 of that (Broadie, Glasserman & Kou 1997). N = 20000 stars: 5 binomial sigma
    // = 0.017 at p ~ 0.4; the control (the walls shifted by 0.5826 sqrt(2 D dt), what the
    // endpoint test alone would give) must be rejected.
    let (res, pop, _) = reduced(KickFrame::FixedCentre);
    let mut dyn_ = dynamics(&res, Mode::Free);
    dyn_.max_step = erasure::units::from_myr(100.0);
    let h = HybridSampler::new(&res, &pop, KickFrame::FixedCentre, 1e3, dyn_.max_step);
    assert!(h.diagnostics().strong_share_of_d < 1e-6);
    let d: f64 = h.weak_diffusion().iter().sum();
    let a = res.half_width();
    let duration = erasure::units::from_gyr(1.0);
    let o = run(&h, &dyn_, 31, 20_000, duration);
    let sigma_step = (2.0 * d * dyn_.max_step).sqrt();
    for (k, &t) in o.times.iter().enumerate() {
        let n = o.escaped[k].len() as f64;
        let p = o.escaped[k].iter().filter(|&&e| e).count() as f64 / n;
        let want = 1.0 - diffusion::free_diffusion_survival(d, a, 0.0, t);
        let shifted = 1.0 - diffusion::free_diffusion_survival(d, a + 0.5826 * sigma_step, 0.0, t);
        let se = (want * (1.0 - want) / n).sqrt();
        eprintln!(
            "t {t:.3}: escaped {p:.4}, series {want:.4} +- {se:.4}, discrete walls {shifted:.4}"
        );
        assert!(
            (p - want).abs() < K_SIGMA * se,
            "t {t}: {p} vs {want} +- {se}"
        );
        if k > 0 {
            assert!(
                (p - shifted).abs() > K_SIGMA * se,
                "t {t}: control {shifted} not rejected"
            );
        }
    }
}

#[test]
fn hybrid_runs_are_bit_identical_across_thread_counts() {
    let (res, pop, _) = reduced(KickFrame::FixedCentre);
    let dyn_ = dynamics(&res, Mode::Pendulum);
    let sampler = RunSampler::Hybrid(Box::new(HybridSampler::new(
        &res,
        &pop,
        KickFrame::FixedCentre,
        0.02,
        dyn_.max_step,
    )));
    let spec = EnsembleSpec {
        seed: 9,
        stars: 16,
        initial: Initial::Island,
        duration: erasure::units::from_gyr(0.5),
        output_interval: erasure::units::from_myr(100.0),
    };
    let one = ensemble::run(&spec, &dyn_, &sampler, Some(1), &|| {}).expect("threads");
    let two = ensemble::run(&spec, &dyn_, &sampler, Some(2), &|| {}).expect("threads");
    assert_eq!(one, two);
}
