//! Integration tests of the analytic diffusion model (paper `sec:many_subhaloes`, docs/design.md 2.4):
//! the factorised D_II = 2 pi (r G/n_phi)^2 P V I against a brute-force integral of the rate
//! density that builds every encounter's vectors, so that the lambda(u) and B(M) factorisation
//! is checked rather than reused.

use erasure::diffusion::{
    diffusion_coefficient, diffusion_coefficient_between, diffusion_coefficient_with_speed_cut,
};
use erasure::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use erasure::resonance::{Resonance, ResonanceOrder};
use erasure::subhalo::velocity::fisher_cosine_density;
use erasure::subhalo::{SubhaloPopulation, SubhaloProfile};
use gauss_quad::legendre::GaussLegendre;
use nalgebra::Vector3;
use std::f64::consts::PI;

fn fiducial(profile: SubhaloProfile) -> (Resonance, SubhaloPopulation) {
    let halo = CoredLogHalo::new(230.0, 0.1);
    let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
    let res = Resonance::new(ResonanceOrder::COROTATION, &halo, &bar).unwrap();
    let pop = SubhaloPopulation::paper_fiducial(profile, res.circular_velocity);
    (res, pop)
}

/// Gauss-Legendre nodes and weights of `n` points on each of `panels` equal panels of [a, b].
fn nodes(n: usize, panels: usize, a: f64, b: f64) -> Vec<(f64, f64)> {
    let rule = GaussLegendre::new(n.try_into().unwrap());
    let w = (b - a) / panels as f64;
    let mut out = Vec::new();
    for p in 0..panels {
        let lo = a + p as f64 * w;
        for &(x, wt) in rule.as_node_weight_pairs() {
            out.push((lo + 0.5 * w * (x + 1.0), 0.5 * w * wt));
        }
    }
    out
}

/// D_II = (1/2) integral n(M) dM  u f(u) du  p(mu | xi(u)) dmu  dchi/(2 pi)  b db dpsi  Delta I^2,
/// Delta I = (r/n_phi) Delta v . e_phi, with the direction of u at angle arccos(mu) from -e_phi
/// and azimuth chi about it, and b_vec = b (cos psi e1 + sin psi e2) in the encounter plane.
/// Nested Gauss-Legendre in (ln M, u, mu, ln b), trapezoid in psi (exact: Delta I^2 is a
/// trigonometric polynomial of degree 2 in psi) and in chi (the integrand is independent of chi
/// by symmetry; two azimuths check that).
fn brute_force_diffusion(
    res: &Resonance,
    pop: &SubhaloPopulation,
    m_lo: f64,
    m_hi: f64,
    u_min: f64,
    mass_points: usize,
) -> f64 {
    let e_phi = Vector3::new(0.0, 1.0, 0.0);
    let (e_r, e_z) = (Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0));
    let law = pop.velocities;
    let r = res.radius;
    let scale = r / res.order.n_phi as f64;
    let u_max = law.star_speed + 9.0 * law.sigma; // f(u) < exp(-40) beyond
    let u_nodes = nodes(32, 2, u_min, u_max);
    let mu_nodes = nodes(24, 1, -1.0, 1.0);
    let chis = [0.3, 0.3 + PI];
    let n_psi = 5;
    let mut total = 0.0;
    for (t, wt) in nodes(mass_points, 2, m_lo.ln(), m_hi.ln()) {
        let m = t.exp();
        let n_m = pop.local_mass_density(r, m) * m * wt;
        let a = pop.profile.scale_radius(m);
        let b_nodes = nodes(48, 2, (1e-4 * a).ln(), pop.max_impact_parameter.ln());
        let mut sum_u = 0.0;
        for &(u, wu) in &u_nodes {
            let xi = law.concentration(u);
            let mut sum_mu = 0.0;
            for &(mu, wmu) in &mu_nodes {
                let sin = (1.0 - mu * mu).sqrt();
                let mut sum_chi = 0.0;
                for &chi in &chis {
                    let u_hat = -mu * e_phi + sin * (chi.cos() * e_r + chi.sin() * e_z);
                    // an orthonormal basis of the encounter plane
                    let helper = if u_hat.x.abs() < 0.9 { e_r } else { e_z };
                    let e1 = u_hat.cross(&helper).normalize();
                    let e2 = u_hat.cross(&e1);
                    let mut sum_b = 0.0;
                    for &(tb, wb) in &b_nodes {
                        let b = tb.exp();
                        let mut sum_psi = 0.0;
                        for k in 0..n_psi {
                            let psi = 0.1 + 2.0 * PI * k as f64 / n_psi as f64;
                            let b_vec = b * (psi.cos() * e1 + psi.sin() * e2);
                            let dv = pop.profile.impulse(m, &b_vec, u);
                            let di = scale * dv.dot(&e_phi);
                            sum_psi += di * di;
                        }
                        sum_b += wb * b * b * sum_psi * 2.0 * PI / n_psi as f64;
                    }
                    sum_chi += sum_b / chis.len() as f64;
                }
                sum_mu += wmu * fisher_cosine_density(mu, xi) * sum_chi;
            }
            sum_u += wu * u * law.speed_density(u) * sum_mu;
        }
        total += n_m * sum_u;
    }
    0.5 * total
}

#[test]
fn factorised_diffusion_coefficient_matches_brute_force_rate_integral_plummer() {
    // Nested rules of 48 x 64 x 24 x 96 points on analytic integrands (plus exact trapezoids in
    // the two azimuths). Measured agreement with the factorised form: ~1e-15 (Plummer) and
    // ~2e-15 (Hernquist, which adds the B quadrature); 1e-11 leaves room for other platforms' libm.
    let (res, pop) = fiducial(SubhaloProfile::plummer(1.0));
    let brute = brute_force_diffusion(&res, &pop, 1e5, 1e10, 0.0, 24);
    let factorised = diffusion_coefficient(&res, &pop, 1e10);
    println!(
        "Plummer: brute / factorised - 1 = {:.2e}",
        brute / factorised - 1.0
    );
    assert!(
        (brute / factorised - 1.0).abs() < 1e-11,
        "brute force {brute:e} vs factorised {factorised:e}"
    );
}

#[test]
fn factorised_diffusion_coefficient_matches_brute_force_for_hernquist_with_cuts() {
    // One mass decade and u >= 50 km/s: the band and speed cut a Monte Carlo would apply.
    // 24 x 64 x 24 x 96 points; tolerance as for Plummer.
    let (res, pop) = fiducial(SubhaloProfile::hernquist(1.0));
    let brute = brute_force_diffusion(&res, &pop, 1e7, 1e8, 50.0, 12);
    let factorised = diffusion_coefficient_with_speed_cut(&res, &pop, 1e7, 1e8, 50.0);
    println!(
        "Hernquist: brute / factorised - 1 = {:.2e}",
        brute / factorised - 1.0
    );
    assert!(
        (brute / factorised - 1.0).abs() < 1e-11,
        "brute force {brute:e} vs factorised {factorised:e}"
    );
}

#[test]
fn exact_hernquist_kick_is_weaker_outside_r_s_and_lowers_d_against_the_papers_approximation() {
    // Appendix A: "the difference is minimal". Exact Hernquist kick vs the Plummer kick with the
    // Hernquist r_s (r_8 = 1.05). The cuspy Hernquist kick is stronger only deep inside r_s
    // (h ~ (b/a^2)(ln(2a/b) - 1) against b/a^2, i.e. for b < ~0.2 a), and weaker from b = a out
    // (at b = a it is 2/3 of Plummer's; far out h = 1/b - (pi/2) a/b^2 against 1/b - a^2/b^3,
    // since the Hernquist enclosed mass converges only as 1 - 2a/r). B weights b h^2 db, so the
    // weaker outer kicks win and D is lower. By how much is a measured number for the validation
    // report, printed here, not asserted.
    let a = 1.3;
    let (p, h) = (SubhaloProfile::plummer(1.0), SubhaloProfile::hernquist(1.0));
    for k in 0..200 {
        let b = a * 10f64.powf(4.0 * k as f64 / 199.0);
        assert!(
            h.impulse_shape(b, a) < p.impulse_shape(b, a),
            "b/a = {}",
            b / a
        );
        let b_in = a * 10f64.powf(-6.0 + 5.0 * k as f64 / 199.0);
        assert!(
            h.impulse_shape(b_in, a) > p.impulse_shape(b_in, a),
            "b/a = {}",
            b_in / a
        );
    }
    let (res, hern) = fiducial(SubhaloProfile::hernquist(1.0));
    let approx = SubhaloPopulation {
        profile: SubhaloProfile {
            kind: erasure::subhalo::ProfileKind::Plummer,
            ..hern.profile
        },
        ..hern
    };
    let d_exact = diffusion_coefficient(&res, &hern, 1e10);
    let d_approx = diffusion_coefficient(&res, &approx, 1e10);
    let rel = d_exact / d_approx - 1.0;
    assert!(rel < 0.0, "relative difference {rel}");
    println!("exact Hernquist D / Plummer-kick approximation - 1 = {rel:.4} (dimensionless)");
    // per decade, additivity holds for the exact profile too
    let bands: f64 = (5..10)
        .map(|d| diffusion_coefficient_between(&res, &hern, 10f64.powi(d), 10f64.powi(d + 1)))
        .sum();
    assert!((bands / d_exact - 1.0).abs() < 1e-12);
}
