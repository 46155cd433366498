//! `erasure figures --quick` through its library call on a tiny input (100 stars per Monte Carlo
//! run, 2 Gyr, a 6 x 3 x 3 flyby grid and 5 x 5 maps with one slow angle): every figure is
//! written as decodable PNG and well-formed SVG under its expected name, is not blank (pixel
//! variance), carries its plotted series' labels, and the figures drawn from reduced runs (only
//! they) carry the "quick: reduced" note.

use erasure::output::figures::figures;
use erasure::output::plot::write;
use erasure::report::figures::all::{FigureData, FigureSizes, figure_data};
use std::sync::{Mutex, OnceLock};

const NAMES: [&str; 21] = [
    "fig_separatrix",
    "fig_dm_properties",
    "fig_potential_vcirc",
    "fig_diffusion_coefficient",
    "fig_timescale",
    "fig_constraints",
    "fig_subhalo_type_compare",
    "fig_d_ii_share_by_impact_parameter",
    "fig_kick_response",
    "fig_DeltaI_grid",
    "fig_comparison_slow",
    "fig_resonance",
    "fig_orbits",
    "fig_orbits_more",
    "fig_mc_escaped",
    "fig_mc_delta_i_rms",
    "fig_mc_mass_decades",
    "fig_mc_kick_frame",
    "fig_mc_kick_distribution",
    "fig_mc_phase_space",
    "fig_mc_rare_events",
];

/// The figures drawn from reduced runs at these sizes.
const REDUCED: [&str; 9] = [
    "fig_DeltaI_grid",
    "fig_comparison_slow",
    "fig_mc_escaped",
    "fig_mc_delta_i_rms",
    "fig_mc_mass_decades",
    "fig_mc_kick_frame",
    "fig_mc_kick_distribution",
    "fig_mc_phase_space",
    "fig_mc_rare_events",
];

fn tiny() -> FigureSizes {
    FigureSizes {
        quick: true,
        mc_stars: 100,
        distribution_stars: 400,
        phase_space_stars: 100,
        rare_event_stars: 60,
        flyby_grid: Some((3, 3, 1)),
        flyby_map: Some((5, 5, 1)),
    }
}

fn svg_texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(str::to_string))
        .collect()
}

/// One call of the progress callback: (stage label, stage index, stage count).
type Progress = (String, usize, usize);

/// The figure data at [`tiny`] sizes over 2 Gyr, with the progress calls it made: computed
/// once per test process, since it is most of this file's time and two tests read it (the
/// figures, and the Table 2 rows and verdicts built from its grid and first run).
fn tiny_data() -> &'static (FigureData, Vec<Progress>) {
    static DATA: OnceLock<(FigureData, Vec<Progress>)> = OnceLock::new();
    DATA.get_or_init(|| {
        let base = erasure::scenario::load(None)
            .unwrap()
            .with_override("ensemble.duration_gyr", toml::Value::Float(2.0))
            .unwrap();
        let calls = Mutex::new(Vec::new());
        let data = figure_data(&base, &tiny(), Some(2), &|label, i, n| {
            calls.lock().unwrap().push((label.to_string(), i, n))
        })
        .unwrap();
        (data, calls.into_inner().unwrap())
    })
}

#[test]
fn quick_figures_are_written_with_their_names_content_and_note() {
    let (all, calls) = tiny_data();
    let (figures, runs) = (&figures(all).unwrap(), &all.runs);
    // eight Monte Carlo runs of the requested size, then six more stages, each announced
    // once, in order
    assert_eq!(runs.len(), 8);
    assert!(runs.iter().all(|r| r.summary.stars == 100));
    assert_eq!(calls.len(), 14);
    assert!(
        calls
            .iter()
            .enumerate()
            .all(|(k, (_, i, n))| *i == k && *n == 14)
    );
    // the rare-event run: the class and sampler of scenarios/rare_events.toml on the base, one
    // ensemble of the requested size per k = 0..8, over the base's 2 Gyr
    let rare = &all.rare_events.report;
    assert_eq!(rare.stars_per_ensemble, 60);
    assert_eq!(
        rare.ensembles.iter().map(|e| e.k).collect::<Vec<_>>(),
        (0..=8).collect::<Vec<u64>>()
    );
    assert_eq!(
        (rare.mass_min_msun, rare.impact_parameter_max_kpc),
        (1e9, 5.0)
    );
    assert_eq!(rare.duration_gyr, 2.0);
    assert!(
        all.rare_events
            .overrides
            .iter()
            .any(|(k, v)| k == "ensemble.weak_kick_limit" && v == "0.005")
    );
    assert_eq!(
        (
            all.flyby_grid.impact_parameters,
            all.flyby_grid.subhalo_speeds
        ),
        (3, 3)
    );

    let names: Vec<&str> = figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, NAMES);
    let dir = tempfile::tempdir().unwrap();
    for f in figures {
        write(f, dir.path()).unwrap();
    }
    if let Ok(keep) = std::env::var("ERASURE_KEEP_TEST_FIGURES") {
        for f in figures {
            write(f, std::path::Path::new(&keep)).unwrap();
        }
    }
    let mut on_disk: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut expected: Vec<String> = NAMES
        .iter()
        .flat_map(|n| [format!("{n}.png"), format!("{n}.svg")])
        .collect();
    expected.sort();
    assert_eq!(
        on_disk, expected,
        "exactly the figures, no stray temp files"
    );

    for name in NAMES {
        let file = std::fs::File::open(dir.path().join(format!("{name}.png"))).unwrap();
        let mut decoder = png::Decoder::new(file);
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let channels = info.color_type.samples();
        let grey: Vec<f64> = buf[..info.buffer_size()]
            .chunks(channels)
            .map(|c| c[..3].iter().map(|&v| v as f64).sum::<f64>() / 3.0)
            .collect();
        let mean = grey.iter().sum::<f64>() / grey.len() as f64;
        let var = grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / grey.len() as f64;
        assert!(var > 100.0, "{name}.png: pixel variance {var}");

        let texts =
            svg_texts(&std::fs::read_to_string(dir.path().join(format!("{name}.svg"))).unwrap());
        let has = |want: &str| texts.iter().any(|t| t.contains(want));
        let quick_note = has("quick: reduced");
        assert_eq!(
            quick_note,
            REDUCED.contains(&name),
            "{name}: the quick note belongs on the figures of reduced runs only"
        );
        if name.starts_with("fig_mc_") {
            assert!(
                has("quick: reduced runs (100 stars per run, 2 Gyr")
                    || has("quick: reduced runs (400 stars")
                    || has("quick: reduced runs (100 stars per ensemble")
                    || has("quick: reduced runs (60 stars per ensemble, one ensemble per k"),
                "{name}: the note states the run size"
            );
        }
        let wanted: &[&str] = match name {
            "fig_mc_escaped" => &[
                "escaped (measured, 68% CI)",
                "J Fokker-Planck prediction",
                "free-series prediction",
                "WDM 3 keV",
                "Ferrers bar",
                "bar as printed",
            ],
            "fig_mc_delta_i_rms" => &["sqrt(2 D_II t)", "Delta I_rms [kpc km/s]", "tidal kicks"],
            "fig_mc_mass_decades" => &["largest kick", "analytic", "measured (68% CI)"],
            "fig_mc_kick_frame" => &["tidal kicks", "fixed-centre against tidal"],
            "fig_d_ii_share_by_impact_parameter" => &["fixed-centre kicks", "tidal kicks"],
            "fig_kick_response" => &[
                "Inertial frame",
                "Galactic-centre frame",
                "u = ",
                "gamma = ",
            ],
            "fig_DeltaI_grid" => &[
                "|Delta I| / (2 Delta I_half)",
                "r_s(M) of the scenario",
                "analytic bar",
                "Ferrers",
                "scale radius r_s [kpc]",
            ],
            "fig_comparison_slow" => &["M = 1e5 M_sun", "M = 1e10 M_sun", "R^2 = ", "b [kpc]"],
            "fig_resonance" => &["equipotentials", "analytic bar", "Ferrers", "y' [kpc]"],
            "fig_orbits" => &[
                "in-plane",
                "vertical",
                "L_z [kpc km/s]",
                "E_J(t) - E_J(0)",
                "Delta I / width",
            ],
            "fig_orbits_more" => &["f_s = 0.1", "f_s = 0.25", "M = 1e10"],
            "fig_mc_kick_distribution" => &[
                "Gaussian of the same variance",
                "2 D_II t",
                "excess kurtosis",
                "probability density",
            ],
            "fig_mc_phase_space" => &["separatrix", "escaped", "Ferrers bar", "t = 8.0 Gyr"],
            "fig_mc_rare_events" => &[
                "P(escape | k class encounters)",
                "t = 2.0 Gyr (68% CI)",
                "unconditioned run",
                "Pois(k; lambda T)",
                "truncation bound",
                "recombined sum_k Pois(k; lambda T) P(escape | k)",
                "scenarios/rare_events.toml",
            ],
            _ => &[],
        };
        for want in wanted {
            assert!(has(want), "{name}.svg lacks {want:?}");
        }
    }
}

/// The validation table is computed: scaling the subhalo density by 10 (an input the paper's
/// numbers do not depend on) changes our t_diff(<1e7 M_sun) by 10x and leaves the paper's column
/// alone; Table 1's rows, which do not depend on the density, stay the same.
#[test]
fn the_validation_table_is_built_from_computed_values() {
    use erasure::report::validation::{impact_integral_rows, validation_markdown, validation_rows};
    let base = erasure::scenario::load(None).unwrap();
    let dense = base
        .with_override("subhaloes.density_scale", toml::Value::Float(10.0))
        .unwrap();
    let a = validation_rows(&base, None, None).unwrap();
    let b = validation_rows(&dense, None, None).unwrap();
    assert_eq!(a.len(), b.len());
    let row = |rows: &[erasure::report::validation::ValidationRow], q: &str| {
        rows.iter()
            .find(|r| r.quantity == q)
            .unwrap_or_else(|| panic!("no row {q:?}"))
            .clone()
    };
    let q = "t_diff(<1e7 M_sun) against the bar age, ours";
    let (ra, rb) = (row(&a, q), row(&b, q));
    assert_eq!(ra.paper, rb.paper);
    let ta: f64 = ra.ours.trim_end_matches(" Gyr").parse().unwrap();
    let tb: f64 = rb.ours.trim_end_matches(" Gyr").parse().unwrap();
    // t_diff is inversely proportional to the density (D_II linear in it); 4 printed digits
    assert!((ta / tb - 10.0).abs() < 0.01, "{ta} / {tb}");
    let t1 = "Delta I_half(OLR) / Delta I_half(CR), Omega_p = 35 km/s/kpc";
    assert_eq!(row(&a, t1), row(&b, t1));
    assert_ne!(validation_markdown(&a), validation_markdown(&b));
    // B_P does not depend on the density; it follows b_max: ln(b_max^2/kappa) - 1 gains
    // 2 ln 2 = 1.386 when b_max doubles
    let bp = "B_P = ln(b_max^2/kappa) - 1, Plummer r_s(M)";
    assert_eq!(row(&a, bp), row(&b, bp));
    assert_eq!(row(&a, bp).ours, "27.150");
    let wide = base
        .with_override(
            "subhaloes.max_impact_parameter_kpc",
            toml::Value::Float(420.0),
        )
        .unwrap();
    // the B rows alone: they need no analytic report, so the wide scenario costs no full table
    let w = impact_integral_rows(&wide).unwrap();
    let bw: f64 = row(&w, bp).ours.parse().unwrap();
    assert!((bw - 27.150 - 2.0 * 2f64.ln()).abs() < 2e-3, "{bw}");
    assert!(row(&w, bp).verdict.starts_with("differs"));
    // the calibrated-kick rows: the calibrated D_II is linear in the density like the impulse
    // one, so their ratio stays and the D_II printed in the paper column scales by 10
    let cal = "calibrated kicks: D_II(<1e10 M_sun) calibrated / impulse, ours";
    let (ca, cb) = (row(&a, cal), row(&b, cal));
    assert_eq!(
        ca.ratio.map(|q| format!("{q:.6}")),
        cb.ratio.map(|q| format!("{q:.6}"))
    );
    assert_ne!(ca.paper, cb.paper);
}

/// The Table 2 rows and the Monte Carlo verdicts are built from the grid and the runs they are
/// given: a tiny grid in the table's layout (that of [`tiny_data`]) gives seven R^2 rows whose
/// values are the grid's own, and a verdict of its first run flips when the prediction is moved
/// outside the interval.
#[test]
fn table2_rows_and_verdicts_follow_their_inputs() {
    use erasure::report::validation::{
        mc_verdict_summary, mc_verdicts, table2_markdown, table2_rows,
    };
    let (data, _) = tiny_data();
    let grid = &data.flyby_grid;
    assert_eq!((grid.impact_parameters, grid.subhalo_speeds), (3, 3));
    let rows = table2_rows(grid);
    let r2: Vec<_> = rows
        .iter()
        .filter(|r| r.source == "tab:r2_scores")
        .collect();
    assert_eq!(r2.len(), 7);
    let d = grid
        .delays_gyr
        .iter()
        .position(|&t| (t - 0.025).abs() < 1e-12)
        .unwrap();
    assert_eq!(r2[0].ours, format!("{:.3}", grid.r2_per_mass[0][d]));
    assert_eq!(r2[6].ours, format!("{:.3}", grid.r2_all_masses[d]));
    assert!(
        table2_markdown(grid)
            .unwrap()
            .contains(&format!("{:.2}", grid.r2_all_masses[0]))
    );

    let v = mc_verdicts(&data.runs[..1], &[1.0]);
    assert_eq!(v.len(), 1);
    let mut moved = v[0].clone();
    moved.j_fp = Some(moved.ci68.1 + 0.1);
    assert_eq!(moved.j_fp_verdict(), "overpredicts");
    moved.j_fp = Some(0.5 * (moved.ci68.0 + moved.ci68.1));
    assert_eq!(moved.j_fp_verdict(), "agrees");
    assert!(mc_verdict_summary(&[moved])[0].contains("agrees within the 68% interval at 1 of 1"));
}
