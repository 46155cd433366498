//! Flybys in the Galactic-centre frame (docs/design.md 2.7): the star feels the
//! host plus the subhalo's acceleration minus the subhalo's acceleration at the centre.
//!
//! Limits: in the impulsive limit (a fast, close passage) each frame's Delta L_z is its own
//! straight-line impulse (the star's alone, or the star's minus the centre's); far away
//! (b >> r) the subhalo's field is nearly uniform over the star's orbit and the Galactic-centre
//! frame removes it, leaving only the tidal part, at most ~2 r/b of the field.

use erasure::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use erasure::orbit::flyby::{Encounter, FlybyOutcome, FlybySetup, Geometry};
use erasure::orbit::{AnalyticBar3d, Bar3d, HostGalaxy};
use erasure::resonance::{Resonance, ResonanceOrder};
use erasure::subhalo::KickFrame;
use erasure::subhalo::ProfileKind;
use erasure::units;

const DELAYS_GYR: [f64; 6] = [0.0, 0.01, 0.025, 0.1, 0.5, 1.0];

/// The star of docs/design.md 2.6 in the A = 0.02 analytic bar (tapered, z_b = 1 kpc, since the
/// encounters are vertical), 2 Gyr at rtol = atol = 1e-11.
fn setup(frame: KickFrame) -> FlybySetup {
    let halo = CoredLogHalo::new(230.0, 0.1);
    let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
    let resonance = Resonance::new(ResonanceOrder::COROTATION, &halo, &bar).unwrap();
    let r = 230.0 / 35.0;
    FlybySetup {
        host: HostGalaxy {
            halo,
            bar: Bar3d::Analytic(AnalyticBar3d::new(bar, Some(1.0))),
        },
        resonance,
        star_radius: r,
        star_speed: halo.circular_velocity(r) + 10.0,
        duration: units::from_gyr(2.5),
        tolerance: 1e-11,
        frame,
    }
}

/// The encounter at two slow angles in one frame.
fn outcomes(encounter: &Encounter, frame: KickFrame) -> Vec<FlybyOutcome> {
    let s = setup(frame);
    let delays: Vec<f64> = DELAYS_GYR.iter().map(|&d| units::from_gyr(d)).collect();
    let orbit = s.unperturbed(units::from_gyr(1.0), 2, &delays).unwrap();
    (0..2)
        .map(|k| s.perturbed(encounter, &orbit, k, s.duration).unwrap())
        .collect()
}

fn vertical(mass: f64, scale_radius: f64, b: f64, w: f64) -> Encounter {
    Encounter {
        kind: ProfileKind::Plummer,
        mass,
        scale_radius,
        impact_parameter: b,
        speed: w,
        geometry: Geometry::Vertical,
    }
}

#[test]
fn each_frame_matches_its_own_impulse_for_a_fast_close_passage() {
    // 1e8 M_sun, r_s = 0.1 kpc, b = 0.5 kpc, |w| = 2000 km/s: the passage lasts
    // b/u ~ 0.25 Myr, so at 10 Myr it is over and the bar has barely acted.
    let w = 2000.0;
    let e = vertical(1e8, 0.1, 0.5, w);
    let inertial = outcomes(&e, KickFrame::FixedCentre);
    let centre = outcomes(&e, KickFrame::GalacticCentre);
    let at = 1; // 0.01 Gyr
    for (i, c) in inertial.iter().zip(&centre) {
        for o in [i, c] {
            let ratio = o.delta_lz_sim[at] / o.delta_lz_impulse;
            assert!((ratio - 1.0).abs() < 0.01, "sim / impulse = {ratio}");
        }
        // The frames differ by the centre's impulse. The orbit's centre sees the subhalo move at
        // w, the rigid-pair impulse lets it see u = w - v_*: they differ at O(v_*/|w|), so allow
        // 2 v_*/|w| = 0.24 of the centre's term.
        let sim = c.delta_lz_sim[at] - i.delta_lz_sim[at];
        let imp = c.delta_lz_impulse - i.delta_lz_impulse;
        assert!(
            imp.abs() > 1e-3 * i.delta_lz_impulse.abs(),
            "centre term {imp}"
        );
        assert!(
            (sim / imp - 1.0).abs() < 2.0 * 240.0 / w,
            "frame difference: orbits {sim}, impulses {imp}"
        );
    }
}

#[test]
fn galactic_centre_frame_removes_the_field_of_a_distant_subhalo() {
    // 1e10 M_sun (r_s = 16.2 kpc) at b = 150 kpc >> r = 6.57 kpc, |w| = 5000 km/s (nearly
    // impulsive: b/u = 29 Myr). In the inertial frame the star takes the subhalo's nearly uniform
    // pull about a fixed centre; in the centre's frame only the tidal field, of relative size
    // at most 2 r/b, is left.
    let b = 150.0;
    let e = vertical(1e10, 16.2, b, 5000.0);
    let inertial = outcomes(&e, KickFrame::FixedCentre);
    let centre = outcomes(&e, KickFrame::GalacticCentre);
    let max_abs = |o: &FlybyOutcome| o.delta_lz_sim.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let bound = 2.0 * 6.57 / b;
    for (i, c) in inertial.iter().zip(&centre) {
        // the inertial kick is real: at 25 Myr a large part of its impulse
        assert!(
            i.delta_lz_sim[2] / i.delta_lz_impulse > 0.4,
            "inertial sim {} vs impulse {}",
            i.delta_lz_sim[2],
            i.delta_lz_impulse
        );
        assert!(
            max_abs(c) < bound * max_abs(i),
            "centre frame {} vs inertial {} (bound {bound})",
            max_abs(c),
            max_abs(i)
        );
        // and the tidal impulse itself is small by the same factor
        assert!(c.delta_lz_impulse.abs() < bound * i.delta_lz_impulse.abs());
    }
}
