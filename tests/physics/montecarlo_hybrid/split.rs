//! 1. The split: the kick limit, the monotone boundary, zero-mean weak kicks, D_weak + D_strong.

use super::*;

pub(super) fn boundaries() -> Vec<(String, ExactSampler, WeakBoundary, f64)> {
    let (res, pop) = fiducial();
    let mut out = Vec::new();
    for (name, profile) in [
        ("plummer", SubhaloProfile::plummer(1.0)),
        ("hernquist", SubhaloProfile::hernquist(1.0)),
    ] {
        for kick in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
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
pub(super) fn largest_weak_kick(
    exact: &ExactSampler,
    b: &WeakBoundary,
    limit: f64,
    shrink: f64,
) -> f64 {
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
        if exact.kick == KickFrame::FixedCentre {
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
pub(super) fn assert_monotone(name: &str, b: &WeakBoundary) {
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
    for kick in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        let exact = ExactSampler::new(&res, &pop, kick);
        let b = fiducial_hybrid(kick).boundary();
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
        let built;
        let h = if limit == 0.05 {
            fiducial_hybrid(KickFrame::FixedCentre)
        } else {
            built = HybridSampler::new(
                &res,
                &pop,
                KickFrame::FixedCentre,
                limit,
                res.libration_period() / 256.0,
            );
            &built
        };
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
    let d = fiducial_hybrid(KickFrame::GalacticCentre).diagnostics();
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
    for kick in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        let hybrid = fiducial_hybrid(kick);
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
