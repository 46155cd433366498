//! The impulse calibrated from orbits (`orbit::kick_response`,
//! `diffusion::calibrated`, `erasure kick-response`).

use erasure::diffusion::calibrated::calibrated_diffusion_coefficient;
use erasure::diffusion::diffusion_coefficient;
use erasure::diffusion::impact_bands::diffusion_by_band;
use erasure::diffusion::tidal::TidalQuadrature;
use erasure::orbit::kick_response::{ResponseSpec, cell_statistics};
use erasure::provenance::{Provenance, json_with_provenance};
use erasure::report::kick_response::{kick_response as compute, spec};
use erasure::subhalo::KickFrame;
use erasure::subhalo::response::ResponseTable;

fn fiducial() -> erasure::scenario::Scenario {
    erasure::scenario::load(None).unwrap()
}

/// The shipped table of the fiducial host (the analytic bar).
fn analytic_table() -> ResponseTable {
    erasure::scenario::response_table::shipped("data/kick_response_analytic.json")
        .unwrap()
        .table
        .clone()
}

/// The fiducial star with an isotropic direction law (sigma huge, so xi -> 0): at the
/// fiducial sigma a fast subhalo's u is nearly along -e_phi and Delta I ~ 1/sqrt(xi) vanishes.
fn isotropic_spec(samples: usize) -> ResponseSpec {
    let mut sp = spec(&fiducial()).unwrap();
    sp.samples = samples;
    sp.velocities.sigma = 1e5;
    sp
}

fn cell(
    sp: &ResponseSpec,
    frame: KickFrame,
    m: f64,
    b: f64,
    u: f64,
) -> erasure::orbit::kick_response::CellStatistics {
    let (tau, _) = sp.libration_period().unwrap();
    let samples: Vec<_> = sp
        .draws(m, b, u)
        .iter()
        .map(|d| sp.measure(frame, m, b, u, d, tau).unwrap())
        .collect();
    cell_statistics(&samples)
}

/// In the impulsive corner (b = 0.5 kpc << r_res, u = 20000 km/s: the encounter lasts
/// sqrt(b^2 + r_s^2)/u = 0.08 Myr against a 180 Myr orbit) the response must be 1 within its
/// error, in both frames. Tolerance 5 sigma (sigma from the spread over 32 directions and slow
/// angles) plus what the module docs bound: the truncated kick (< 4/K^2 = 2.5e-3 in R for
/// K = 40) and the star's motion during the encounter (the lever arm of the parallel force,
/// ~ (v b/(u r)) ln(u/(Omega b)) ~ 6e-3 here). Control: a distant, slower encounter
/// (b = 60 kpc, u = 600 km/s, b/u = 0.1 Gyr, half the orbital period) must be rejected. (At
/// u < v_* some directions leave the subhalo nearly at rest in the Galaxy; those cells have
/// heavy-tailed responses in the Galactic-centre frame and make no sharp control.)
#[test]
fn response_is_one_in_the_impulsive_corner_and_not_for_slow_encounters() {
    let sp = isotropic_spec(32);
    let bias = 4.0 / sp.crossing_times.powi(2) + 6e-3;
    for frame in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        let st = cell(&sp, frame, 1e8, 0.5, 20000.0);
        assert!(
            (st.response - 1.0).abs() < 5.0 * st.response_error + bias,
            "{frame:?}: R = {} +- {}",
            st.response,
            st.response_error
        );
        assert!(
            (st.slope - 1.0).abs() < 5.0 * st.slope_error + bias,
            "{frame:?}: slope = {} +- {}",
            st.slope,
            st.slope_error
        );
        assert!(
            st.response_error < 0.02,
            "{frame:?}: the test has no power: {st:?}"
        );
        let slow = cell(&sp, frame, 1e8, 60.0, 600.0);
        assert!(
            (slow.response - 1.0).abs() > 5.0 * slow.response_error,
            "{frame:?}: the slow encounter is not told apart: {slow:?}"
        );
    }
}

/// The measured Delta I of an orbit kicked by the exact impulse equals the impulse formula
/// (x x Delta v)_z / n_phi up to what the linearised pendulum leaves out: the back-propagation
/// over s ~ 0.2 Gyr uses the model's |alpha| and ignores d(epsilon)/dI, which the fiducial run
/// shows as a median excess of 6% (90% of cells within 0.93-1.09, `meas/imp`); `response` compares the real
/// encounter with this impulse-kicked orbit measured the same way, so that excess cancels.
/// Tolerance: 10% plus 5 sigma of the spread over 24 encounters. (The control that the
/// measurement can fail is the slow cell of the test above.)
#[test]
fn measured_delta_i_of_an_exact_impulse_is_the_impulse() {
    let sp = isotropic_spec(24);
    for frame in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        let st = cell(&sp, frame, 1e8, 0.5, 20000.0);
        assert!(
            (st.measurement_slope - 1.0).abs() < 0.1 + 5.0 * st.measurement_slope_error,
            "{frame:?}: {st:?}"
        );
    }
}

/// A table of R = 1 everywhere gives the impulse D_II: exactly (to quadrature) for the fixed
/// centre, and the band sum of the tidal D_II for the Galactic-centre frame.
#[test]
fn unit_response_gives_the_impulse_diffusion_coefficient() {
    let s = fiducial();
    let res = s.resonance().unwrap();
    let pop = s.population();
    let table = ResponseTable::unit(
        vec![1e8, 1e9, 1e10],
        vec![1.0, 5.0, 30.0, 210.0],
        vec![200.0, 400.0, 700.0],
    );
    let d = diffusion_coefficient(&res, &pop, pop.mass_function.mass_max);
    let dc = calibrated_diffusion_coefficient(&res, &pop, &table, KickFrame::FixedCentre);
    assert!(((dc - d) / d).abs() < 1e-9, "{dc} vs {d}");
    let edges = [0.0, pop.max_impact_parameter];
    let dt: f64 = diffusion_by_band(&res, &pop, &edges, true, &TidalQuadrature::STANDARD)
        .iter()
        .sum();
    let dct = calibrated_diffusion_coefficient(&res, &pop, &table, KickFrame::GalacticCentre);
    // the per-band mass quadrature splits the 1-per-decade panels at the band edges: ~3e-6
    assert!(((dct - dt) / dt).abs() < 2e-5, "{dct} vs {dt}");
    // and a response of 1/2 everywhere halves both (not a tautology of the unit table)
    let mut half = table.clone();
    half.response_inertial.iter_mut().for_each(|r| *r = 0.5);
    half.response_galactic_centre
        .iter_mut()
        .for_each(|r| *r = 0.5);
    let b_min_part = |frame| calibrated_diffusion_coefficient(&res, &pop, &half, frame);
    // below b_min = 1 kpc R = 1, so the result lies strictly between D/2 and D
    let h = b_min_part(KickFrame::FixedCentre);
    assert!(h > 0.5 * d && h < 0.52 * d, "{h} vs {d}");
}

/// The shipped table is what the command computes: on a reduced grid whose nodes are nodes of
/// the default grid (the end masses, impact parameters and speeds, 8 samples), each reduced cell's R
/// agrees with the shipped one within 5 combined standard errors (the reduced cell redraws the
/// first 8 of the shipped cell's 64 encounters, so they are correlated and this is
/// conservative). The shipped provenance names the default scenario.
#[test]
fn shipped_table_is_what_the_command_computes() {
    let shipped = analytic_table();
    let text = erasure::scenario::response_table::SHIPPED[0].json;
    let json: serde_json::Value = serde_json::from_str(text).unwrap();
    // made from the embedded fiducial scenario (no scenario file on the command line)
    let command = json["provenance"]["command"].as_str().unwrap();
    assert!(command.contains("kick-response --set"), "{command}");
    let recorded = erasure::scenario::parse(
        json["provenance"]["scenario_toml"].as_str().unwrap(),
        "recorded",
    )
    .unwrap();
    assert_eq!(recorded.bar, fiducial().bar);
    let reduced = erasure::scenario::parse(
        "[kick_response]\nmasses = 2\nimpact_parameters = 2\nspeeds = 2\nsamples = 8\n",
        "reduced",
    )
    .unwrap();
    let r = compute(&reduced, &|| {}).unwrap();
    let find = |axis: &[f64], v: f64| axis.iter().position(|&x| x == v).expect("a shipped node");
    let mut compared = 0;
    for (frame, cells, values, errors) in [
        (
            "inertial",
            &r.inertial.cells,
            &shipped.response_inertial,
            &shipped.response_inertial_error,
        ),
        (
            "galactic_centre",
            &r.galactic_centre.cells,
            &shipped.response_galactic_centre,
            &shipped.response_galactic_centre_error,
        ),
    ] {
        for c in cells {
            let (i, j, k) = (
                find(&shipped.masses_msun, c.mass_msun),
                find(&shipped.impact_parameters_kpc, c.impact_parameter_kpc),
                find(&shipped.speeds_km_s, c.speed_km_s),
            );
            let idx = (i * shipped.impact_parameters_kpc.len() + j) * shipped.speeds_km_s.len() + k;
            let sigma = (c.response_error.powi(2) + errors[idx].powi(2)).sqrt();
            assert!(
                (c.response - values[idx]).abs() <= 5.0 * sigma + 1e-12,
                "{frame} cell M {} b {} u {}: reduced {} +- {}, shipped {} +- {}",
                c.mass_msun,
                c.impact_parameter_kpc,
                c.speed_km_s,
                c.response,
                c.response_error,
                values[idx],
                errors[idx]
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 2 * 2 * 2 * 2);
}

/// The JSON document carries the provenance: command line, version, git commit, seed and the
/// resolved scenario (which parses back to the same grid).
#[test]
fn json_carries_the_provenance() {
    let s = erasure::scenario::parse(
        "seed = 7\n[kick_response]\nmasses = 1\nimpact_parameters = 1\nspeeds = 1\nsamples = 2\n",
        "tiny",
    )
    .unwrap();
    let r = compute(&s, &|| {}).unwrap();
    let text = json_with_provenance(&Provenance::of(&s), &r).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let p = &v["provenance"];
    assert_eq!(p["seed"], 7);
    assert!(p["command"].is_string());
    assert_eq!(p["version"], erasure::provenance::VERSION);
    assert_eq!(p["git_commit"], erasure::provenance::git_commit());
    let again = erasure::scenario::parse(p["scenario_toml"].as_str().unwrap(), "again").unwrap();
    assert_eq!(again.kick_response, s.kick_response);
    assert_eq!(v["inertial"]["cells"].as_array().unwrap().len(), 1);
    assert!(v["table"]["response_inertial"][0].is_number());
}

/// The HDF5 file reads back: root provenance (command, seed, scenario that parses back,
/// version, git_commit), and a `units` and a `description` attribute on every dataset.
#[test]
fn hdf5_file_reads_back_with_units_descriptions_and_provenance() {
    use hdf5::types::VarLenUnicode;
    let s = erasure::scenario::parse(
        "seed = 11\n[kick_response]\nmasses = 1\nimpact_parameters = 2\nspeeds = 1\nsamples = 3\n",
        "tiny",
    )
    .unwrap();
    let r = compute(&s, &|| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("erasure-h5-kick-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("kick.h5");
    erasure::output::kick_response_hdf5::write(&path, &r, &Provenance::of(&s)).unwrap();
    let f = hdf5::File::open(&path).unwrap();
    assert_eq!(f.attr("seed").unwrap().read_scalar::<u64>().unwrap(), 11);
    let toml: VarLenUnicode = f.attr("scenario").unwrap().read_scalar().unwrap();
    let again = erasure::scenario::parse(toml.as_str(), "stored").unwrap();
    assert_eq!(again.resolved, s.resolved);
    for name in [
        "version",
        "git_commit",
        "command",
        "definition",
        "approximations",
    ] {
        let v: VarLenUnicode = f.attr(name).unwrap().read_scalar().unwrap();
        assert!(!v.as_str().is_empty(), "{name}");
    }
    let check = |ds: hdf5::Dataset, name: &str| {
        for a in ["units", "description"] {
            let v: VarLenUnicode = ds.attr(a).unwrap().read_scalar().unwrap();
            assert!(!v.as_str().is_empty(), "{name} {a}");
        }
    };
    for name in f.member_names().unwrap() {
        if let Ok(g) = f.group(&name) {
            for d in g.member_names().unwrap() {
                check(g.dataset(&d).unwrap(), &d);
            }
        } else {
            check(f.dataset(&name).unwrap(), &name);
        }
    }
    let response: Vec<f64> = f.dataset("inertial/response").unwrap().read_raw().unwrap();
    assert_eq!(response, r.table.response_inertial);
    let sim: Vec<f64> = f
        .dataset("galactic_centre/delta_i_sim_kpc_km_s")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(sim.len(), 2 * 3);
    std::fs::remove_dir_all(dir).unwrap();
}

/// The fiducial CDM t_diff(<1e10 M_sun) and erasure mass (t_diff(<M) = 8 Gyr) for impulse and
/// calibrated kicks in both frames, for the three bars (validation/README_kicks.md). Minutes
/// (the tidal quadratures and 20 replicas of the table per calibrated value):
/// `cargo test --release --test physics kick_response -- --ignored --nocapture`.
/// Check: the calibrated fixed-centre D_II is below the impulse one (the distant encounters that
/// carry 94% of it respond with R << 1) and the replicas' mean is within 3 sigma of the central
/// value.
#[test]
#[ignore]
fn calibrated_diffusion_times_of_the_three_bars() {
    use erasure::diffusion::calibrated::calibrated_diffusion_spread;
    use erasure::diffusion::diffusion_time;
    use erasure::diffusion::tidal::diffusion_coefficient as tidal_d;
    use erasure::galaxy::BarNormalisation;
    use erasure::scenario::BarModel;
    use erasure::units;
    let s0 = fiducial();
    for (name, s, table) in [
        (
            "analytic, corotation",
            s0.clone(),
            "data/kick_response_analytic.json",
        ),
        (
            "analytic, as_printed",
            s0.with_bar(BarModel::Analytic, BarNormalisation::AsPrinted),
            "data/kick_response_as_printed.json",
        ),
        (
            "Ferrers (ferrers_* keys)",
            s0.with_bar(BarModel::Ferrers, BarNormalisation::Corotation),
            "data/kick_response_ferrers.json",
        ),
    ] {
        // each bar's own table (the one `response = "calibrated"` chooses for it), where one is
        // shipped
        let Ok(loaded) = erasure::scenario::response_table::shipped(table) else {
            println!("{name}: no shipped table ({table})");
            continue;
        };
        let table = loaded.table.clone();
        let res = s.resonance().unwrap();
        let hw = res.half_width();
        let d_at = |m_max: f64, which: usize| {
            let mut pop = s.population();
            pop.mass_function.mass_max = m_max;
            match which {
                0 => diffusion_coefficient(&res, &pop, m_max),
                1 => tidal_d(&res, &pop, true, &TidalQuadrature::STANDARD),
                2 => calibrated_diffusion_coefficient(&res, &pop, &table, KickFrame::FixedCentre),
                _ => {
                    calibrated_diffusion_coefficient(&res, &pop, &table, KickFrame::GalacticCentre)
                }
            }
        };
        let t_gyr = |d: f64| units::to_gyr(diffusion_time(hw, d));
        let per_gyr = units::per_time_unit_to_per_gyr;
        for (w, label) in [
            "impulse, fixed centre",
            "impulse, tidal",
            "calibrated, inertial",
            "calibrated, galactic_centre",
        ]
        .iter()
        .enumerate()
        {
            let d = d_at(1e10, w);
            let t_of = |m: f64| t_gyr(d_at(m, w));
            let erasure_mass = (t_of(1e10) <= 8.0).then(|| {
                let (mut lo, mut hi) = (1e5f64.ln() + 1e-6, 1e10f64.ln());
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if t_of(mid.exp()) > 8.0 {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                (0.5 * (lo + hi)).exp()
            });
            let spread = if w >= 2 {
                let frame = if w == 2 {
                    KickFrame::FixedCentre
                } else {
                    KickFrame::GalacticCentre
                };
                let (m, sd) =
                    calibrated_diffusion_spread(&res, &s.population(), &table, frame, 20, 1);
                assert!(
                    (m - d).abs() < 3.0 * sd,
                    "{name} {label}: replicas {m} +- {sd} vs {d}"
                );
                format!(
                    "; replicas D = {:.2} +- {:.2} kpc^2 (km/s)^2/Gyr, t_diff in [{:.3}, {:.3}] Gyr",
                    per_gyr(m),
                    per_gyr(sd),
                    t_gyr(m + sd),
                    t_gyr(m - sd)
                )
            } else {
                String::new()
            };
            println!(
                "{name} | {label} | D_II(<1e10) = {:.2} kpc^2 (km/s)^2/Gyr | t_diff = {:.3} Gyr | erasure mass {}{spread}",
                per_gyr(d),
                t_gyr(d),
                erasure_mass.map_or("none (t_diff > 8 Gyr)".to_string(), |m| format!(
                    "{m:.2e} M_sun"
                ))
            );
        }
        assert!(d_at(1e10, 2) < d_at(1e10, 0));
    }
}

/// `[subhaloes] response` parses and is validated with the key named in the error.
#[test]
fn response_key_parses_and_a_bad_value_names_it() {
    use erasure::scenario::ResponseModel;
    assert_eq!(fiducial().subhaloes.response, ResponseModel::Impulse);
    let s = erasure::scenario::parse(
        "[subhaloes]\nresponse = \"calibrated\"\n[ensemble]\nsampler = \"exact\"\n",
        "r",
    )
    .unwrap();
    assert_eq!(s.subhaloes.response, ResponseModel::Calibrated);
    let e = erasure::scenario::parse("[subhaloes]\nresponse = \"orbits\"\n", "r.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("r.toml") && e.contains("subhaloes.response") && e.contains("\"calibrated\""),
        "{e}"
    );
    let e = erasure::scenario::parse("[kick_response]\nspeeds = 0\n", "k.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("kick_response.speeds"), "{e}");
}

/// `[subhaloes] response = "calibrated"` makes `erasure analytic`'s cumulative D_II the
/// calibrated integral of the shipped table (and the impulse one otherwise).
#[test]
fn analytic_report_uses_the_calibrated_response_when_asked() {
    use erasure::diffusion::calibrated::calibrated_diffusion_coefficient;
    use erasure::subhalo::KickFrame;
    let impulse = fiducial();
    let calibrated = impulse
        .with_overrides(&[
            (
                "ensemble.sampler".into(),
                toml::Value::String("exact".into()),
            ),
            (
                "subhaloes.response".into(),
                toml::Value::String("calibrated".into()),
            ),
        ])
        .unwrap();
    let last = |s: &erasure::scenario::Scenario| {
        erasure::report::analytic(s)
            .unwrap()
            .cumulative
            .last()
            .unwrap()
            .d_ii_kpc2_km2_s2_per_gyr
    };
    let res = calibrated.resonance().unwrap();
    let want = erasure::units::per_time_unit_to_per_gyr(calibrated_diffusion_coefficient(
        &res,
        &calibrated.population(),
        &analytic_table(),
        KickFrame::FixedCentre,
    ));
    assert!((last(&calibrated) / want - 1.0).abs() < 1e-12);
    let paper = erasure::units::per_time_unit_to_per_gyr(
        erasure::diffusion::diffusion_coefficient(&res, &impulse.population(), 1e10),
    );
    assert!((last(&impulse) / paper - 1.0).abs() < 1e-12);
    // the distant encounters that carry the paper's D_II kick far less than the impulse says
    assert!(want < 0.5 * paper, "calibrated {want} vs impulse {paper}");
}

/// With `response = "calibrated"` the exact sampler draws the same encounters in the same order
/// and scales each kick by sqrt(R(M, b, u)) of the shipped table: two code paths that must agree.
#[test]
fn calibrated_sampler_scales_each_kick_by_the_root_of_the_response() {
    use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler};
    use erasure::subhalo::KickFrame;
    let s = fiducial();
    let res = s.resonance().unwrap();
    let pop = s.population();
    let table = analytic_table();
    for (kick, frame) in [
        (KickFrame::FixedCentre, KickFrame::FixedCentre),
        (KickFrame::GalacticCentre, KickFrame::GalacticCentre),
    ] {
        let plain = ExactSampler::new(&res, &pop, kick);
        let calibrated = plain.clone().with_response(table.clone());
        let (mut a, mut b) = (
            erasure::rng::star_stream(5, 0),
            erasure::rng::star_stream(5, 0),
        );
        let mut scaled = 0;
        for _ in 0..20000 {
            let e = plain.sample(&mut a);
            let c = calibrated.sample(&mut b);
            assert_eq!(
                (e.mass, e.impact_parameter, e.speed),
                (c.mass, c.impact_parameter, c.speed)
            );
            let r = table.response(frame, e.mass, e.impact_parameter, e.speed);
            assert!((c.delta_i - e.delta_i * r.max(0.0).sqrt()).abs() <= 1e-12 * e.delta_i.abs());
            scaled += (r != 1.0) as usize;
        }
        // most encounters are distant (b > 1 kpc), where the table applies
        assert!(scaled > 19000, "{kick:?}: only {scaled} kicks scaled");
    }
}

/// `response = "calibrated"` loads with the default hybrid sampler (fixed-centre kicks: its
/// calibrated split, `montecarlo::hybrid` "Calibrated response") and with the exact one; the
/// pairs the hybrid still refuses are in `tests/physics/scenario_errors.rs`.
#[test]
fn calibrated_response_loads_with_either_sampler() {
    let text = "[subhaloes]\nresponse = \"calibrated\"\n";
    assert!(erasure::scenario::parse(text, "calibrated.toml").is_ok());
    let exact = format!("{text}[ensemble]\nsampler = \"exact\"\n");
    assert!(erasure::scenario::parse(&exact, "calibrated.toml").is_ok());
}

/// The slow-action change of the star `sp` flies, 8 Gyr after a v_phi kick of `dv` km/s at
/// t = 0, over dv: the amplitude |(delta_x, (omega/|alpha|) delta_theta)| of the kick-response
/// read-out at 10 times (module docs of `orbit::kick_response`).
fn separation_per_kick(sp: &ResponseSpec, dv: f64) -> Vec<f64> {
    use erasure::orbit::potential::equations_of_motion;
    let y0 = sp.initial_state();
    let (tau_lib, _) = sp.libration_period().unwrap();
    let n_phi = sp.resonance.order.n_phi as f64;
    let scale = 2.0 * std::f64::consts::PI / tau_lib / sp.resonance.alpha.abs();
    let t_end = erasure::units::from_gyr(8.0);
    let outputs: Vec<f64> = (1..=10).map(|i| t_end * i as f64 / 10.0).collect();
    let run = |y: [f64; 6]| {
        sp.integrator()
            .integrate(equations_of_motion(&sp.host), 0.0, y, t_end, &[], &outputs)
            .unwrap()
            .outputs
    };
    let lz = |y: &[f64; 6]| y[0] * y[4] - y[1] * y[3];
    let mut kicked = y0;
    kicked[3] -= dv; // the star moves along -x at t = 0 (docs/design.md 2.6)
    run(kicked)
        .iter()
        .zip(&run(y0))
        .map(|(p, q)| {
            let dx = (lz(p) - lz(q)) / n_phi;
            let dphi = (p[1].atan2(p[0]) - q[1].atan2(q[0]) + std::f64::consts::PI)
                .rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI;
            dx.hypot(scale * n_phi * dphi) / dv
        })
        .collect()
}

// The kick response reads a flyby as the linear response of a regular orbit. If the star's
// orbit were chaotic, nearby orbits would separate exponentially and a read-out many crossing
// times after the encounter would measure that growth, not the kick. Both bars' stars are
// regular: over 8 Gyr the separation per unit kick neither grows beyond a few times its start
// nor depends on the kick's size from 1e-6 to 1e-2 km/s (linear response).
#[test]
fn the_test_star_orbit_is_regular_in_both_bars() {
    for scenario in [None, Some("scenarios/ferrers_bar.toml")] {
        let s = erasure::scenario::load(scenario.map(std::path::Path::new)).unwrap();
        let sp = spec(&s).unwrap();
        let small = separation_per_kick(&sp, 1e-6);
        let large = separation_per_kick(&sp, 1e-2);
        for (i, (a, b)) in small.iter().zip(&large).enumerate() {
            assert!(
                (a - b).abs() < 0.01 * a,
                "{scenario:?}: not linear at output {i}: {a} vs {b}"
            );
            assert!(
                *a < 10.0 * small[0],
                "{scenario:?}: separation grows, {a} vs {} at 0.8 Gyr",
                small[0]
            );
        }
    }
}
