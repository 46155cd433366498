//! Where D_II comes from: its share by impact-parameter band, fixed-centre and
//! tidal, checked against independent computations of the same integrals.

use erasure::diffusion;
use erasure::diffusion::impact_bands::{
    diffusion_by_band, fixed_centre_by_band, shares, standard_edges,
};
use erasure::diffusion::tidal::{self, TidalQuadrature};
use erasure::math::quad::gauss_legendre_log;
use erasure::resonance::Resonance;
use erasure::subhalo::SubhaloPopulation;

fn fiducial() -> (Resonance, SubhaloPopulation) {
    let scenario = erasure::scenario::load(None).expect("embedded scenario");
    (
        scenario.resonance().expect("resonance"),
        scenario.population(),
    )
}

#[test]
fn fixed_centre_bands_add_up_to_the_closed_form_d_ii() {
    let (res, pop) = fiducial();
    let edges = standard_edges(res.radius, pop.max_impact_parameter);
    assert_eq!(edges.len(), 5, "{edges:?}");
    let bands = fixed_centre_by_band(&res, &pop, &edges);
    let total = diffusion::diffusion_coefficient(&res, &pop, pop.mass_function.mass_max);
    let sum: f64 = bands.iter().sum();
    // both are the same mass quadrature of a telescoping sum of closed-form B(M; b): round-off
    assert!((sum / total - 1.0).abs() < 1e-10, "{sum} vs {total}");
}

#[test]
fn fixed_centre_share_beyond_10_kpc_matches_a_direct_impact_integral() {
    // Independent of the closed form of B: integrate 2 b h(b)^2 over b in [10, b_max] by
    // Gauss-Legendre in ln b at every mass node, against the band computed from closed forms.
    let (res, pop) = fiducial();
    let edges = [0.0, 10.0, pop.max_impact_parameter];
    let bands = fixed_centre_by_band(&res, &pop, &edges);
    let share = bands[1] / (bands[0] + bands[1]);
    let mf = &pop.mass_function;
    let profile = &pop.profile;
    let outer = mf.integrate(mf.mass_min, mf.mass_max, |m| {
        let r_s = profile.scale_radius(m);
        let b = gauss_legendre_log(
            |b| 2.0 * b * profile.impulse_shape(b, r_s).powi(2),
            10.0,
            pop.max_impact_parameter,
            0.5,
        );
        m * m * b
    });
    let all = mf.integrate(mf.mass_min, mf.mass_max, |m| {
        m * m * profile.impact_integral(m, pop.max_impact_parameter)
    });
    let direct = outer / all;
    assert!((share - direct).abs() < 1e-9, "{share} vs {direct}");
    // the statement for the fiducial model: about 94% of D_II from beyond 10 kpc
    assert!(share > 0.9 && share < 0.97, "share beyond 10 kpc {share}");
}

#[test]
fn star_only_quadrature_reproduces_the_closed_form_bands() {
    // The tidal band machinery run on the star's impulse alone must give the closed-form bands:
    // this checks the band clipping, the polar grids and the outer quadrature together.
    let (res, pop) = fiducial();
    let edges = standard_edges(res.radius, pop.max_impact_parameter);
    let closed = fixed_centre_by_band(&res, &pop, &edges);
    let quad = diffusion_by_band(&res, &pop, &edges, false, &TidalQuadrature::STANDARD);
    for (i, (c, q)) in closed.iter().zip(&quad).enumerate() {
        assert!(
            (q / c - 1.0).abs() < 1e-4,
            "band {i}: quadrature {q} vs closed {c}"
        );
    }
}

#[test]
fn tidal_bands_tile_the_tidal_d_ii_and_are_converged() {
    let (res, pop) = fiducial();
    let edges = standard_edges(res.radius, pop.max_impact_parameter);
    let std = diffusion_by_band(&res, &pop, &edges, true, &TidalQuadrature::STANDARD);
    let fine = diffusion_by_band(&res, &pop, &edges, true, &TidalQuadrature::FINE);
    let total = tidal::diffusion_coefficient(&res, &pop, true, &TidalQuadrature::STANDARD);
    let sum: f64 = std.iter().sum();
    // tidal::diffusion_coefficient cuts the centre's half at rho < b_max about the centre, the
    // bands at |b| < b_max about the star: they differ by O((r/b_max)^3) ~ 3e-5, plus quadrature
    assert!(
        (sum / total - 1.0).abs() < 2e-3,
        "bands {sum} vs D_tidal {total}"
    );
    let sum_fine: f64 = fine.iter().sum();
    for (i, (a, b)) in std.iter().zip(&fine).enumerate() {
        // each band's share converged to better than 0.5% of the total
        assert!(
            (a / sum - b / sum_fine).abs() < 5e-3,
            "band {i}: standard share {} vs fine {}",
            a / sum,
            b / sum_fine
        );
        assert!(*a >= 0.0);
    }
}

#[test]
fn shares_sum_to_one_and_tidal_moves_weight_inwards() {
    let (res, pop) = fiducial();
    let edges = standard_edges(res.radius, pop.max_impact_parameter);
    let s = shares(&res, &pop, &edges, &TidalQuadrature::STANDARD);
    let (f, t): (f64, f64) = s.iter().fold((0.0, 0.0), |(f, t), b| {
        (f + b.share_fixed_centre, t + b.share_tidal)
    });
    assert!((f - 1.0).abs() < 1e-12 && (t - 1.0).abs() < 1e-12);
    // The tidal kick falls as r/b^2 beyond b ~ r: the outermost band carries less of the tidal
    // D than of the fixed-centre D (the fixed-centre integrand of B falls only as 1/b).
    let last = s.last().unwrap();
    assert!(last.share_tidal < last.share_fixed_centre, "{last:?}");
}

#[test]
fn the_analytic_report_carries_the_band_shares() {
    let scenario = erasure::scenario::load(None).expect("embedded scenario");
    let report = erasure::report::analytic(&scenario).expect("report");
    let bands = &report.d_ii_share_by_impact_parameter;
    assert_eq!(bands.len(), 4);
    assert_eq!(bands[0].b_lo_kpc, 0.0);
    assert_eq!(bands[3].b_hi_kpc, scenario.subhaloes.max_impact_parameter);
    let json = serde_json::to_value(&report).unwrap();
    let first = &json["d_ii_share_by_impact_parameter"][0];
    for key in ["b_lo_kpc", "b_hi_kpc", "share_fixed_centre", "share_tidal"] {
        assert!(first[key].is_number(), "{key} missing: {first}");
    }
}
