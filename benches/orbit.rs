//! Time per 8-Gyr perturbed flyby orbit (DOP853, the star of docs/design.md 2.6, a 1e8 M_sun Plummer
//! subhalo at b = r_s, |w| = 200 km/s, vertical) and the relative Jacobi error the same
//! integrator reaches on the unperturbed orbit, for the analytic and the Ferrers bar at rtol =
//! atol = 1e-12 and 1e-8. Reference (docs/design.md 2.6): Agama's DOP853 takes ~25-35 ms per orbit
//! at 1e-12 and 12-16 ms at 1e-8 on this kind of machine.
//!
//! Run: `cargo bench --bench orbit` (one core; a few seconds).

use erasure::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use erasure::orbit::bar_fourier::bar_resonance;
use erasure::orbit::flyby::{Encounter, FlybySetup, Geometry};
use erasure::orbit::{AnalyticBar3d, Bar3d, FerrersBar, HostGalaxy};
use erasure::resonance::ResonanceOrder;
use erasure::subhalo::KickFrame;
use erasure::subhalo::ProfileKind;
use erasure::units;
use std::time::Instant;

fn main() {
    let halo = CoredLogHalo::new(230.0, 0.1);
    let analytic = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
    let bars = [
        (
            "analytic",
            Bar3d::Analytic(AnalyticBar3d::new(analytic, None)),
        ),
        (
            "Ferrers",
            Bar3d::Ferrers(FerrersBar::new(10f64.powf(9.15), 3.5, 0.4, 1.0 / 3.5, 35.0).unwrap()),
        ),
    ];
    let encounter = Encounter {
        kind: ProfileKind::Plummer,
        mass: 1e8,
        scale_radius: 1.62,
        impact_parameter: 1.62,
        speed: 200.0,
        geometry: Geometry::Vertical,
    };
    println!(
        "bar       tolerance  ms/orbit  force evals/orbit  relative Jacobi error (unperturbed, 8 Gyr)"
    );
    for (name, bar) in bars {
        for tolerance in [1e-12, 1e-8] {
            let host = HostGalaxy {
                halo,
                bar: bar.clone(),
            };
            let resonance = bar_resonance(&host, ResonanceOrder::COROTATION).unwrap();
            let r = 230.0 / 35.0;
            let setup = FlybySetup {
                host,
                resonance,
                star_radius: r,
                star_speed: halo.circular_velocity(r) + 10.0,
                duration: units::from_gyr(8.0),
                tolerance,
                frame: KickFrame::FixedCentre,
            };
            let orbit = setup
                .unperturbed(units::from_gyr(2.0), 8, &[units::from_gyr(0.025)])
                .unwrap();
            let reps = 8;
            let start = Instant::now();
            let mut evals = 0;
            for k in 0..reps {
                evals += setup
                    .perturbed(&encounter, &orbit, k, setup.duration)
                    .unwrap()
                    .evaluations;
            }
            let ms = 1e3 * start.elapsed().as_secs_f64() / reps as f64;
            println!(
                "{name:9} {tolerance:9.0e}  {ms:8.2}  {:17}  {:.2e}",
                evals / reps,
                orbit.jacobi_error
            );
        }
    }
}
