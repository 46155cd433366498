//! 2. The strong sampler against the exact sampler restricted to b <= b*(M, u).

use super::*;

#[test]
fn strong_sampler_draws_the_exact_strong_encounters() {
    // Exact draws of the top decade restricted to b <= b*(M, u) against the strong sampler:
    // two-sample KS on M, u, b and Delta I at p > 1e-6 (with ~2e4 exact strong draws and 4e4
    // strong-sampler draws this detects sup |Delta F| > 2.69 sqrt(1/2e4 + 1/4e4) = 0.023), and
    // the strong rate: the exact strong fraction times Gamma against the thinned rate measured
    // from the proposals, and against the quadrature, each within 5 binomial sigma.
    let (res, fid) = fiducial();
    for (case, (profile, kick)) in [
        (SubhaloProfile::plummer(1.0), KickFrame::FixedCentre),
        (SubhaloProfile::plummer(1.0), KickFrame::GalacticCentre),
        (SubhaloProfile::hernquist(1.0), KickFrame::FixedCentre),
        (SubhaloProfile::plummer(1.0), KickFrame::GalacticCentre),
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
pub(super) fn check_strong_sampler(name: &str, exact: &ExactSampler, hybrid: &HybridSampler) {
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
