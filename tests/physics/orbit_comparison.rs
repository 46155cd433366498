//! The verdict of the three-way comparison (`report::orbit_comparison`,
//! validation/README_orbits.md), on small versions of scenarios/orbit_comparison.toml (density
//! 10, M >= 1e8 M_sun, b <= 50 kpc, fixed centre): 16 orbit stars over 0.5 Gyr against 4000
//! pendulum stars with each kick model, a few seconds.
//!
//! What the full comparison measured (200 orbit stars, 2000 pendulum stars, 8 Gyr): the orbits'
//! D = <X^2>/(2t) is a fifth of the impulse pendulum's (z from -16 to -23 at every output time)
//! and within 0.3 to 2.8 combined standard errors of the calibrated pendulum's; escapes from the
//! island centre are 0.285 of the orbits at 8 Gyr, 0.823 of the impulse pendulum's stars and
//! 0.032 of the calibrated one's. The tests check what a small sample can: the D relation from
//! the centre, and the escapes of stars started near the separatrix.

use erasure::report::orbit_comparison::{Comparison, compare};
use std::path::Path;
use toml::Value::{Float, Integer, String as Text};

fn small(extra: &[(&str, toml::Value)]) -> Comparison {
    let base = erasure::scenario::load(Some(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/orbit_comparison.toml"
    ))))
    .unwrap();
    let mut o: Vec<erasure::scenario::Override> = [
        ("ensemble.duration_gyr", Float(0.5)),
        ("ensemble.output_interval_myr", Float(250.0)),
        ("orbits.stars", Integer(16)),
        ("ensemble.stars", Integer(4000)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    o.extend(extra.iter().map(|(k, v)| (k.to_string(), v.clone())));
    compare(&base.with_overrides(&o).unwrap(), Some(2), &|| {}).unwrap()
}

#[test]
fn orbit_diffusion_is_the_calibrated_pendulums_not_the_impulse_one() {
    // From the island centre: at every output time the orbits' D lies more than 5 combined
    // standard errors below the impulse pendulum's, and nearer the calibrated pendulum's than
    // the impulse one's in ratio. (Only the lower side is tested against the calibrated D: 16
    // heavy-tailed stars underestimate their own standard error; the full run's agreement is
    // in validation/README_orbits.md.)
    let c = small(&[]);
    assert_eq!(c.rows.len(), 2);
    for r in &c.rows {
        let (orb, imp, cal) = (r.orbits.d, r.impulse.d, r.calibrated.d);
        eprintln!(
            "t = {} Gyr: D orbits {orb:.0} +- {:.0}, impulse {imp:.0}, calibrated {cal:.0} \
             (kpc km/s)^2/Gyr; z vs impulse {:.1}, vs calibrated {:.1}",
            r.time_gyr, r.orbits.d_stderr, r.z_d_impulse, r.z_d_calibrated
        );
        assert!(r.z_d_impulse < -5.0, "{r:?}");
        assert!(
            (orb / cal).ln().abs() < (orb / imp).ln().abs(),
            "nearer the impulse D: {r:?}"
        );
    }
}

#[test]
fn near_the_separatrix_orbits_escape_later_than_either_pendulum() {
    // Stars started on the pendulum's J = 0.8 J_sep libration orbit: by 0.5 Gyr the calibrated
    // pendulum has lost a third of them (0.34 measured) and the impulse one 0.71, the orbits
    // none of 16. The test: the orbits' escapes are below what either pendulum's fraction
    // allows for 16 stars at a binomial tail probability of 5e-3 (0 of 16 at p = 0.34
    // has 1.4e-3).
    let c = small(&[
        ("ensemble.initial", Text("orbit".into())),
        ("ensemble.libration_amplitude", Float(0.8)),
    ]);
    let last = c.rows.last().unwrap();
    let n = c.orbit_stars;
    let k = (last.orbits.escaped * n as f64).round() as u64;
    // P(X <= k) for X ~ Binomial(n, p)
    let tail = |p: f64| -> f64 {
        let mut term = (1.0 - p).powi(n as i32);
        let mut sum = term;
        for j in 0..k {
            term *= (n - j) as f64 / (j + 1) as f64 * p / (1.0 - p);
            sum += term;
        }
        sum
    };
    eprintln!(
        "t = {} Gyr: escaped orbits {k} of {n}, calibrated {:.3}, impulse {:.3}",
        last.time_gyr, last.calibrated.escaped, last.impulse.escaped
    );
    for p in [last.calibrated.escaped, last.impulse.escaped] {
        assert!(tail(p) < 5e-3, "{k} of {n} escapes is likely at p = {p}");
    }
}
