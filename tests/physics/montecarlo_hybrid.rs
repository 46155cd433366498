//! The hybrid sampler against the exact one: two code paths that must agree.
//!
//! 1. The split: no weak encounter exceeds the kick limit L (brute force over random geometries,
//!    with a control that a boundary 20% too small is caught), b*(M, u) is monotone, the weak
//!    kicks have zero mean, and the strong and weak parts of D add up to the analytic D.
//! 2. The strong sampler: its (M, u, b, Delta I) against the exact sampler's draws restricted to
//!    b <= b*(M, u) (two-sample KS), and its rate against the exact strong fraction.
//! 3. Whole ensembles: exact and hybrid runs of the same scenario give the same escaped and
//!    untrapped fractions, tail probabilities P(|X| > c) of the kick sum X, D_measured and
//!    Delta I_rms (all within k = 5 combined standard errors) and the same distribution of X
//!    (two-sample KS at p > 1e-6), over several seeds, three weak-kick limits, free and pendulum
//!    modes, fixed-centre and tidal kicks; and a deliberately bad setting (a limit of 1e3
//!    Delta I_half, which turns the whole heavy-tailed process into one Gaussian) is rejected by
//!    the same comparison, so the test can fail.
//! 4. The calibrated response (`[subhaloes] response = "calibrated"`, fixed-centre kicks): the
//!    calibrated weak set is bounded by L (with controls), b* stays monotone, the calibrated
//!    D_weak matches a Monte Carlo of the calibrated weak encounters, the strong sampler draws
//!    the calibrated exact sampler's strong encounters, and whole ensembles agree as in 3 (two
//!    limits and the bad setting in each mode; the impulse's hybrid against the calibrated
//!    exact run is rejected too).
//!
//! The reduced ensemble scenario: the fiducial resonance (the corotation bar, Delta I_half = 151
//! kpc km/s, tau_lib = 0.88 Gyr) and population restricted to M in [1e9, 1e10] M_sun (88% of the
//! fiducial D_II and all of its single-kick escapes) with the density x 20, run for 1 Gyr, so that
//! D t / Delta I_half^2 = 0.4 (escapes are common: ~0.3 of the stars in free mode) while a star
//! meets only ~9e3 encounters (the exact side affordable). It exercises every code path of the
//! hybrid: the cell table and thinning, the weak Gaussian per decade and per stretch between
//! kicks, the Brownian-bridge crossing, the stepped free mode, both kick models. The lower decades,
//! left out here, only add weak variance, whose value is checked by quadrature in test 1 (and
//! they are in the strong-sampler tests).

use erasure::diffusion::calibrated::{ResponseTable, calibrated_diffusion_coefficient};
use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler, KickModel};
use erasure::montecarlo::hybrid::{HybridSampler, RunSampler, WeakBoundary};
use erasure::montecarlo::star::{Initial, Mode, StarDynamics, StarState, single_kick_threshold};
use erasure::montecarlo::{ensemble, ensemble::EnsembleSpec};
use erasure::orbit::flyby::Frame;
use erasure::resonance::Resonance;
use erasure::rng::star_stream;
use erasure::subhalo::{SubhaloPopulation, SubhaloProfile};
use erasure::{diffusion, scenario};
use rand::RngExt;
use rayon::prelude::*;

const K_SIGMA: f64 = 5.0;
const P_MIN: f64 = 1e-6;
/// Stars per ensemble run (exact and hybrid alike): with escaped fractions p ~ 0.1-0.4 the
/// two-proportion standard error is sqrt(2 p (1 - p) / 5000) = 0.006-0.010, so k = 5 resolves
/// differences of 0.03-0.05; the bad setting differs by more (measured: z = 6-8 with fixed-centre
/// kicks; the tidal control runs with 4 x STARS, see `hybrid_equals_exact_tidal`).
const STARS: u64 = 5000;

fn fiducial() -> (Resonance, SubhaloPopulation) {
    let s = scenario::load(None).expect("the embedded fiducial scenario");
    (s.resonance().expect("a resonance"), s.population())
}

/// The reduced ensemble scenario of `kick` (module docs): the fiducial resonance with a bar
/// weaker by `bar_factor` in epsilon, the population restricted to [1e8, 1e10] M_sun, and the
/// run's duration (internal time).
fn reduced(kick: KickModel) -> (Resonance, SubhaloPopulation, f64) {
    let (mut res, mut pop) = fiducial();
    let (bar_factor, duration_gyr) = match kick {
        KickModel::FixedCentre => (25.0, 1.0),
        KickModel::Tidal => (100.0, 2.0),
    };
    res.epsilon /= bar_factor;
    pop.mass_function.mass_min = 1e8;
    (res, pop, erasure::units::from_gyr(duration_gyr))
}

fn dynamics(res: &Resonance, mode: Mode) -> StarDynamics {
    StarDynamics {
        mode,
        pendulum: res.pendulum(),
        max_step: res.libration_period() / 256.0,
        single_kick_threshold: single_kick_threshold(res.half_width()),
    }
}

/// Asymptotic Kolmogorov p-value of the two-sample KS statistic d (sizes n, m), with Stephens'
/// correction on the effective size n m / (n + m).
fn ks_two_sample_p(a: &[f64], b: &[f64]) -> f64 {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (n, m) = (a.len(), b.len());
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < n && j < m {
        let x = a[i].min(b[j]);
        while i < n && a[i] <= x {
            i += 1;
        }
        while j < m && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / n as f64 - j as f64 / m as f64).abs());
    }
    let ne = (n * m) as f64 / (n + m) as f64;
    let lambda = (ne.sqrt() + 0.12 + 0.11 / ne.sqrt()) * d;
    let mut p = 0.0;
    for k in 1..200 {
        let kf = k as f64;
        let term = 2.0 * (-1f64).powi(k - 1) * (-2.0 * kf * kf * lambda * lambda).exp();
        p += term;
        if term.abs() < 1e-16 {
            break;
        }
    }
    p.clamp(0.0, 1.0)
}

// ---------------------------------------------------------------------------------------------
// 1. the split

fn boundaries() -> Vec<(String, ExactSampler, WeakBoundary, f64)> {
    let (res, pop) = fiducial();
    let mut out = Vec::new();
    for (name, profile) in [
        ("plummer", SubhaloProfile::plummer(1.0)),
        ("hernquist", SubhaloProfile::hernquist(1.0)),
    ] {
        for kick in [KickModel::FixedCentre, KickModel::Tidal] {
            let mut p = pop;
            p.profile = profile;
            let exact = ExactSampler::new(&res, &p, kick);
            let limit = 0.05 * res.half_width();
            let b = WeakBoundary::new(
                kick,
                profile,
                exact.kick_scale(),
                limit,
                res.radius,
                p.max_impact_parameter,
            );
            out.push((format!("{name} {kick:?}"), exact, b, limit));
        }
    }
    out
}

/// For random (M, u) (M log-uniform over 1e5..1e10 M_sun, u uniform on 0.5..800 km/s), kicks
/// by the exact sampler's own kick code on a disc just beyond b* (or, where b* = 0, a disc of
/// radius max(3 r_s, 3 r)), random directions and impact points: the largest |Delta I| / L over
/// those with b > `shrink` x b*.
fn largest_weak_kick(exact: &ExactSampler, b: &WeakBoundary, limit: f64, shrink: f64) -> f64 {
    let mut rng = star_stream(77, 0);
    let mut worst = 0.0f64;
    for _ in 0..40_000 {
        let mass = 1e5 * 1e5f64.powf(rng.random::<f64>());
        let u = 0.5 + 799.5 * rng.random::<f64>();
        let b_star = b.radius(mass, u) * shrink;
        if b_star >= b.max_impact_parameter {
            continue;
        }
        let r_s = b.profile.scale_radius(mass);
        let disc = if b_star > 0.0 {
            (1.5 * b_star).min(b.max_impact_parameter)
        } else {
            (3.0 * r_s).max(3.0 * b.radius)
        };
        for _ in 0..8 {
            let e = exact.kick_on_disc(&mut rng, mass, u, disc);
            if e.impact_parameter > b_star {
                worst = worst.max(e.delta_i.abs() / limit);
            }
        }
    }
    worst
}

#[test]
fn no_weak_encounter_exceeds_the_kick_limit() {
    for (name, exact, b, limit) in boundaries() {
        let worst = largest_weak_kick(&exact, &b, limit, 1.0);
        eprintln!("{name}: largest weak kick {worst:.4} L");
        assert!(worst <= 1.0 + 1e-9, "{name}: a weak kick of {worst} L");
        // the fixed-centre bound is attained for u_hat perpendicular to e_phi and b_vec along
        // e_phi: random geometries come close to it (the bound is not vacuous)
        if exact.kick == KickModel::FixedCentre {
            assert!(worst > 0.9, "{name}: largest weak kick only {worst} L");
        }
        // control: a boundary 20% too small lets kicks above L through, and the brute force
        // sees them
        let control = largest_weak_kick(&exact, &b, limit, 0.8);
        assert!(control > 1.0, "{name}: control not detected ({control} L)");
    }
}

/// b*(M, u) non-decreasing in M and non-increasing in u on a grid (M 1e5..1e10 M_sun, 20 per
/// decade; u 0.5..1000.5 km/s by 5).
fn assert_monotone(name: &str, b: &WeakBoundary) {
    let masses: Vec<f64> = (0..=100)
        .map(|k| 1e5 * 10f64.powf(k as f64 / 20.0))
        .collect();
    let speeds: Vec<f64> = (0..=200).map(|k| 0.5 + 5.0 * k as f64).collect();
    for &u in &speeds {
        for w in masses.windows(2) {
            assert!(
                b.radius(w[1], u) >= b.radius(w[0], u),
                "{name}: b* falls with M at {:e}, u {u}",
                w[0]
            );
        }
    }
    for &m in &masses {
        for w in speeds.windows(2) {
            assert!(
                b.radius(m, w[1]) <= b.radius(m, w[0]),
                "{name}: b* grows with u at M {m:e}, u {}",
                w[0]
            );
        }
    }
}

#[test]
fn weak_boundary_is_monotone_in_mass_and_speed() {
    for (name, _, b, _) in boundaries() {
        assert_monotone(&name, &b);
    }
}

#[test]
fn weak_kicks_have_zero_mean() {
    // exact encounters of the full process, kept if weak: mean Delta I against its standard
    // error (the weak kicks are bounded by L, so the sample variance is a reliable error);
    // 5 sigma, N = 4e5 per kick model.
    let (res, pop) = fiducial();
    for kick in [KickModel::FixedCentre, KickModel::Tidal] {
        let exact = ExactSampler::new(&res, &pop, kick);
        let hybrid = HybridSampler::new(&res, &pop, kick, 0.05, res.libration_period() / 256.0);
        let b = hybrid.boundary();
        let mut rng = star_stream(5, kick as u64);
        let (mut s1, mut s2, mut n) = (0.0, 0.0, 0.0);
        for _ in 0..400_000 {
            let e = exact.sample(&mut rng);
            if e.impact_parameter > b.radius(e.mass, e.speed) {
                s1 += e.delta_i;
                s2 += e.delta_i * e.delta_i;
                n += 1.0;
            }
        }
        let mean = s1 / n;
        let se = ((s2 / n - mean * mean) / n).sqrt();
        assert!(mean.abs() < K_SIGMA * se, "{kick:?}: mean {mean} +- {se}");
    }
}

/// D_strong of the fixed-centre Plummer split by quadrature in the order (M, u), b-integral in
/// closed form: B_s(M, u) = ln(1 + b*^2/r_s^2) - b*^2/(b*^2 + r_s^2), u split where b* = b_max,
/// and at u0 where b* drops to 0; independent of the (M, rho) order the sampler's D_weak uses.
fn strong_diffusion_by_speed(
    res: &Resonance,
    pop: &SubhaloPopulation,
    b: &WeakBoundary,
    lo: f64,
    hi: f64,
) -> f64 {
    use erasure::math::quad::{gauss_legendre, gauss_legendre_log};
    use erasure::subhalo::velocity::lambda;
    let v = pop.velocities;
    let b_max = pop.max_impact_parameter;
    let per_mass = |m: f64| {
        let r_s = pop.profile.scale_radius(m);
        let big_b = |bs: f64| {
            let x = bs * bs / (r_s * r_s);
            x.ln_1p() - x / (1.0 + x)
        };
        let u0 = b.all_weak_speed(m);
        let u_full = (b.kick_scale * m * pop.profile.impulse_shape(b_max, r_s) / b.limit).min(u0);
        let w = |u: f64| lambda(v.concentration(u)) * v.speed_density(u) / u;
        let full = gauss_legendre(w, 0.0, u_full, 40) * big_b(b_max);
        let part = gauss_legendre(|u| w(u) * big_b(b.radius(m, u)), u_full, u0, 200);
        m * m * (full + part)
    };
    let r = res.radius;
    let k = b.kick_scale;
    let local = pop.radial.density(r) * pop.density_scale;
    0.5 * std::f64::consts::PI
        * k
        * k
        * local
        * gauss_legendre_log(|m| pop.mass_function.density(m) * per_mass(m), lo, hi, 0.25)
}

#[test]
fn strong_and_weak_diffusion_add_up_to_the_analytic_d() {
    let (res, pop) = fiducial();
    for limit in [0.02, 0.05, 0.1] {
        let h = HybridSampler::new(
            &res,
            &pop,
            KickModel::FixedCentre,
            limit,
            res.libration_period() / 256.0,
        );
        let weak = h.weak_diffusion();
        let edges = h.mass_bin_edges().to_vec();
        for (i, w) in edges.windows(2).enumerate() {
            let strong = strong_diffusion_by_speed(&res, &pop, h.boundary(), w[0], w[1]);
            let total = diffusion::diffusion_coefficient_between(&res, &pop, w[0], w[1]);
            let rel = (strong + weak[i]) / total - 1.0;
            eprintln!(
                "limit {limit}, decade {:e}: (strong + weak)/D - 1 = {rel:.2e}",
                w[0]
            );
            assert!(
                rel.abs() < 1e-8,
                "limit {limit}, decade {:e}: strong {strong} + weak {} vs {total} ({rel:e})",
                w[0],
                weak[i]
            );
        }
    }
    // tidal: the hybrid's total (the quadrature its weak part is computed with, twice the mass
    // nodes) against the tidal module's D at the same STANDARD resolution (measured: 5e-7)
    let h = HybridSampler::new(
        &res,
        &pop,
        KickModel::Tidal,
        0.05,
        res.libration_period() / 256.0,
    );
    let d = h.diagnostics();
    let tidal = erasure::diffusion::tidal::diffusion_coefficient(
        &res,
        &pop,
        true,
        &erasure::diffusion::tidal::TidalQuadrature::STANDARD,
    );
    let total = erasure::units::per_gyr_to_per_time_unit(d.d_total_kpc2_km2_s2_per_gyr);
    eprintln!("tidal D: hybrid quadrature {total:.6e}, tidal.rs STANDARD {tidal:.6e}");
    assert!(
        (total / tidal - 1.0).abs() < 1e-4,
        "tidal D {total} vs {tidal}"
    );
    assert!(d.d_weak_kpc2_km2_s2_per_gyr < d.d_total_kpc2_km2_s2_per_gyr);
}

#[test]
fn weak_diffusion_matches_a_monte_carlo_of_the_weak_encounters() {
    // D_weak of a decade = (Gamma_decade / 2) E[Delta I^2 ; weak], estimated from exact draws of
    // that decade alone. The weak kicks are bounded by L, so the standard error from the sample
    // variance of Delta I^2 is reliable where E[Delta I^4] / E[Delta I^2]^2 is moderate
    // (kappa_step dt Gamma ~ 10-200 for the two top decades: relative errors of 1-3% with
    // N = 4e5); an independent check of the (M, rho) quadratures, tidal ones above all.
    let (res, fid) = fiducial();
    for kick in [KickModel::FixedCentre, KickModel::Tidal] {
        let hybrid = HybridSampler::new(&res, &fid, kick, 0.05, res.libration_period() / 256.0);
        let weak = hybrid.weak_diffusion();
        let edges = hybrid.mass_bin_edges().to_vec();
        for i in [3usize, 4] {
            let mut pop = fid;
            pop.mass_function.mass_min = edges[i];
            pop.mass_function.mass_max = edges[i + 1];
            let exact = ExactSampler::new(&res, &pop, kick);
            let b = hybrid.boundary();
            let mut rng = star_stream(21, i as u64);
            let n = 400_000;
            let (mut s2, mut s4) = (0.0, 0.0);
            for _ in 0..n {
                let e = exact.sample(&mut rng);
                if e.impact_parameter > b.radius(e.mass, e.speed) {
                    let q = e.delta_i * e.delta_i;
                    s2 += q;
                    s4 += q * q;
                }
            }
            let (m2, m4) = (s2 / n as f64, s4 / n as f64);
            let d_mc = 0.5 * exact.rate() * m2;
            let se = 0.5 * exact.rate() * ((m4 - m2 * m2) / n as f64).sqrt();
            eprintln!(
                "{kick:?} decade {:e}: D_weak quadrature {:.4e}, Monte Carlo {:.4e} +- {:.1e}",
                edges[i], weak[i], d_mc, se
            );
            assert!(
                (d_mc - weak[i]).abs() < K_SIGMA * se,
                "{kick:?} decade {:e}: quadrature {} vs Monte Carlo {d_mc} +- {se}",
                edges[i],
                weak[i]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. the strong sampler

#[test]
fn strong_sampler_draws_the_exact_strong_encounters() {
    // Exact draws of the top decade restricted to b <= b*(M, u) against the strong sampler:
    // two-sample KS on M, u, b and Delta I at p > 1e-6 (with ~2e4 exact strong draws and 4e4
    // strong-sampler draws this detects sup |Delta F| > 2.69 sqrt(1/2e4 + 1/4e4) = 0.023), and
    // the strong rate: the exact strong fraction times Gamma against the thinned rate measured
    // from the proposals, and against the quadrature, each within 5 binomial sigma.
    let (res, fid) = fiducial();
    for (case, (profile, kick)) in [
        (SubhaloProfile::plummer(1.0), KickModel::FixedCentre),
        (SubhaloProfile::plummer(1.0), KickModel::Tidal),
        (SubhaloProfile::hernquist(1.0), KickModel::FixedCentre),
        (SubhaloProfile::plummer(1.0), KickModel::Tidal),
    ]
    .into_iter()
    .enumerate()
    {
        let mut pop = fid;
        pop.profile = profile;
        pop.mass_function.mass_min = 1e8;
        if case == 3 {
            // a 3 keV WDM mass function (M_hm = 3.6e8 M_sun inside the range): the cells'
            // restricted MassSamplers reject by S(M)
            pop.mass_function.half_mode_mass =
                Some(erasure::subhalo::MassFunction::half_mode_mass(3.0));
        }
        let limit = 0.05;
        let exact = ExactSampler::new(&res, &pop, kick);
        let hybrid = HybridSampler::new(&res, &pop, kick, limit, res.libration_period() / 256.0);
        let name = format!("{:?} {kick:?} (case {case})", profile.kind);
        check_strong_sampler(&name, &exact, &hybrid);
    }
}

/// The strong sampler of `hybrid` against the draws of `exact` restricted to b <= b*(M, u)
/// (`strong_sampler_draws_the_exact_strong_encounters`).
fn check_strong_sampler(name: &str, exact: &ExactSampler, hybrid: &HybridSampler) {
    let b = hybrid.boundary();
    let mut rng = star_stream(11, 0);
    let n_exact = 1_500_000;
    let mut strong = Vec::new();
    for _ in 0..n_exact {
        let e = exact.sample(&mut rng);
        if e.impact_parameter <= b.radius(e.mass, e.speed) {
            strong.push(e);
        }
    }
    let mut rng = star_stream(12, 0);
    let (mut accepted, mut proposals) = (Vec::new(), 0u64);
    while accepted.len() < 40_000 {
        proposals += 1;
        if let Some(e) = hybrid.next_event(&mut rng) {
            accepted.push(e);
        }
    }
    let pick = |v: &[erasure::montecarlo::Encounter],
                f: fn(&erasure::montecarlo::Encounter) -> f64| {
        v.iter().map(f).collect::<Vec<f64>>()
    };
    for (what, f) in [
        (
            "mass",
            (|e: &erasure::montecarlo::Encounter| e.mass) as fn(&_) -> f64,
        ),
        ("speed", |e| e.speed),
        ("impact parameter", |e| e.impact_parameter),
        ("kick", |e| e.delta_i),
    ] {
        let p = ks_two_sample_p(&pick(&strong, f), &pick(&accepted, f));
        assert!(p > P_MIN, "{name}: strong {what} KS p = {p:e}");
    }
    let gamma = exact.rate();
    let f_exact = strong.len() as f64 / n_exact as f64;
    let rate_exact = gamma * f_exact;
    let se_exact = gamma * (f_exact * (1.0 - f_exact) / n_exact as f64).sqrt();
    let acc = accepted.len() as f64 / proposals as f64;
    let rate_thin = hybrid.rate() * acc;
    let se_thin = hybrid.rate() * (acc * (1.0 - acc) / proposals as f64).sqrt();
    let z = (rate_exact - rate_thin) / (se_exact * se_exact + se_thin * se_thin).sqrt();
    assert!(
        z.abs() < K_SIGMA,
        "{name}: strong rate {rate_exact} vs {rate_thin} (z {z})"
    );
    let quad =
        erasure::units::per_gyr_to_per_time_unit(hybrid.diagnostics().strong_rate_per_myr * 1e3);
    let zq = (rate_exact - quad) / se_exact;
    assert!(
        zq.abs() < K_SIGMA,
        "{name}: strong rate {rate_exact} vs quadrature {quad}"
    );
}

// ---------------------------------------------------------------------------------------------
// 3. whole ensembles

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
/// (usually too small, docs/design.md 2.5): they are kept because the issue asks for them, at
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

fn agrees(c: &(f64, f64, String)) -> bool {
    c.0 < K_SIGMA && c.1 > P_MIN
}

/// One exact run and hybrid runs at `limits`, compared; returns the comparisons.
fn ensemble_case(
    kick: KickModel,
    mode: Mode,
    seed: u64,
    limits: &[f64],
) -> Vec<(f64, (f64, f64, String))> {
    ensemble_case_with_stars(kick, mode, seed, limits, STARS)
}

/// [`ensemble_case`] with `stars` stars per run.
fn ensemble_case_with_stars(
    kick: KickModel,
    mode: Mode,
    seed: u64,
    limits: &[f64],
    stars: u64,
) -> Vec<(f64, (f64, f64, String))> {
    let (res, pop, duration) = reduced(kick);
    let dyn_ = dynamics(&res, mode);
    let d = match kick {
        KickModel::FixedCentre => diffusion::diffusion_coefficient(&res, &pop, 1e10),
        KickModel::Tidal => erasure::diffusion::tidal::diffusion_coefficient(
            &res,
            &pop,
            true,
            &erasure::diffusion::tidal::TidalQuadrature::STANDARD,
        ),
    };
    let exact = ExactSampler::new(&res, &pop, kick);
    let hybrid = |limit| HybridSampler::new(&res, &pop, kick, limit, dyn_.max_step);
    compare_runs(&exact, &hybrid, &dyn_, d, duration, seed, limits, stars)
}

/// The exact run of `exact` and the runs of `hybrid(limit)` at `limits` (seeds `seed` and
/// `seed` + 1000), compared.
#[allow(clippy::too_many_arguments)]
fn compare_runs(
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

fn check(cases: &[(f64, (f64, f64, String))], what: &str) {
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
            KickModel::FixedCentre,
            Mode::Pendulum,
            1,
            &[0.05, 0.1, 0.25, 1e3],
        ),
        "fixed centre, pendulum, seed 1",
    );
    check(
        &ensemble_case(KickModel::FixedCentre, Mode::Pendulum, 2, &[0.1]),
        "fixed centre, pendulum, seed 2",
    );
}

#[test]
fn hybrid_equals_exact_fixed_centre_free() {
    check(
        &ensemble_case(KickModel::FixedCentre, Mode::Free, 3, &[0.1, 1e3]),
        "fixed centre, free, seed 3",
    );
}

#[test]
fn hybrid_equals_exact_tidal() {
    check(
        &ensemble_case(KickModel::Tidal, Mode::Pendulum, 4, &[0.05, 0.1, 0.25]),
        "tidal, pendulum, seed 4",
    );
    // The tidal control has less power than the fixed-centre ones: at 5000 stars its largest
    // |z| was 3.4-4.5 over five seeds (the escaped fractions at the first and last times, of
    // opposite signs), below k = 5. Four times the stars doubles the expected z (~7-9).
    check(
        &ensemble_case_with_stars(KickModel::Tidal, Mode::Free, 5, &[0.1, 1e3], 4 * STARS),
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
    let (res, pop, _) = reduced(KickModel::FixedCentre);
    let mut dyn_ = dynamics(&res, Mode::Free);
    dyn_.max_step = erasure::units::from_myr(100.0);
    let h = HybridSampler::new(&res, &pop, KickModel::FixedCentre, 1e3, dyn_.max_step);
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
    let (res, pop, _) = reduced(KickModel::FixedCentre);
    let dyn_ = dynamics(&res, Mode::Pendulum);
    let sampler = RunSampler::Hybrid(Box::new(HybridSampler::new(
        &res,
        &pop,
        KickModel::FixedCentre,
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

// ---------------------------------------------------------------------------------------------
// 4. the calibrated response (`[subhaloes] response = "calibrated"`, fixed-centre kicks)

fn shipped_table() -> ResponseTable {
    ResponseTable::shipped().expect("the shipped response table")
}

/// The calibrated exact sampler and split of the fiducial population at L = 0.05 Delta I_half,
/// Plummer and Hernquist, and the uncalibrated split of the same kicks (the control).
fn calibrated_boundaries() -> Vec<(String, ExactSampler, WeakBoundary, WeakBoundary, f64)> {
    let table = shipped_table();
    let envelope = table.envelope(Frame::Inertial);
    boundaries()
        .into_iter()
        .filter(|(_, exact, _, _)| exact.kick == KickModel::FixedCentre)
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
    // profile): none beyond L; the controls (the same split 20% too small, and the impulse's
    // split, which ignores R up to 68 at M = 1e10 M_sun, b = 1 kpc) let kicks above L through.
    for (name, exact, calibrated, impulse, limit) in calibrated_boundaries() {
        let worst = largest_weak_kick(&exact, &calibrated, limit, 1.0);
        let shrunk = largest_weak_kick(&exact, &calibrated, limit, 0.8);
        let uncalibrated = largest_weak_kick(&exact, &impulse, limit, 1.0);
        eprintln!(
            "{name}: largest weak kick {worst:.4} L; controls: split x 0.8 {shrunk:.3} L, \
             impulse split {uncalibrated:.3} L"
        );
        assert!(worst <= 1.0 + 1e-9, "{name}: a weak kick of {worst} L");
        // the envelope bounds R over all speeds and lighter masses, yet random geometries still
        // come within 11% of L (measured 0.894 L Plummer, 0.898 L Hernquist): not vacuous
        assert!(worst > 0.8, "{name}: largest weak kick only {worst} L");
        assert!(
            shrunk > 1.0,
            "{name}: control (x 0.8) not detected ({shrunk} L)"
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
    let kick = KickModel::FixedCentre;
    for limit in [0.05, 0.25] {
        let step = res.libration_period() / 256.0;
        let hybrid = HybridSampler::with_response(&res, &fid, kick, limit, step, Some(&table));
        let impulse = HybridSampler::new(&res, &fid, kick, limit, step);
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
        let d_cal = calibrated_diffusion_coefficient(&res, &fid, &table, Frame::Inertial);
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
    let kick = KickModel::FixedCentre;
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
    let d = calibrated_diffusion_coefficient(&res, &pop, &table, Frame::Inertial);
    let kick = KickModel::FixedCentre;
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
