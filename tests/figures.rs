//! `erasure figures --quick` through its library call on a tiny input (100 stars per Monte Carlo
//! run, 2 Gyr): every figure is written as decodable PNG and well-formed SVG under its expected
//! name, is not blank (pixel variance), carries its plotted series' labels, and the Monte Carlo
//! figures (only they) carry the "quick: reduced runs" note.

use erasure::output::figures::all_figures;
use erasure::output::plot::write;

const NAMES: [&str; 13] = [
    "fig_separatrix",
    "fig_dm_properties",
    "fig_potential_vcirc",
    "fig_diffusion_coefficient",
    "fig_timescale",
    "fig_constraints",
    "fig_subhalo_type_compare",
    "fig_d_ii_share_by_impact_parameter",
    "fig_kick_response",
    "fig_mc_escaped",
    "fig_mc_delta_i_rms",
    "fig_mc_mass_decades",
    "fig_mc_kick_frame",
];

fn svg_texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(str::to_string))
        .collect()
}

#[test]
fn quick_figures_are_written_with_their_names_content_and_note() {
    let base = erasure::scenario::load(None)
        .unwrap()
        .with_override("ensemble.duration_gyr", toml::Value::Float(2.0))
        .unwrap();
    let calls = std::sync::Mutex::new(Vec::new());
    let (figures, runs) = all_figures(&base, 100, true, Some(2), &|label, i, n| {
        calls.lock().unwrap().push((label.to_string(), i, n))
    })
    .unwrap();
    // six Monte Carlo runs of the requested size, each announced once, in order
    assert_eq!(runs.len(), 6);
    assert!(runs.iter().all(|r| r.summary.stars == 100));
    let calls = calls.into_inner().unwrap();
    assert_eq!(calls.len(), 6);
    assert!(
        calls
            .iter()
            .enumerate()
            .all(|(k, (_, i, n))| *i == k && *n == 6)
    );

    let names: Vec<&str> = figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, NAMES);
    let dir = tempfile::tempdir().unwrap();
    for f in &figures {
        write(f, dir.path()).unwrap();
    }
    if let Ok(keep) = std::env::var("ERASURE_KEEP_TEST_FIGURES") {
        for f in &figures {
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
        let mut reader = png::Decoder::new(file).read_info().unwrap();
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
        let quick_note = has("quick: reduced runs (100 stars per run, 2 Gyr");
        assert_eq!(
            quick_note,
            name.starts_with("fig_mc_"),
            "{name}: the quick note belongs on the Monte Carlo figures only"
        );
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
    use erasure::report::figures::{validation_markdown, validation_rows};
    let base = erasure::scenario::load(None).unwrap();
    let dense = base
        .with_override("subhaloes.density_scale", toml::Value::Float(10.0))
        .unwrap();
    let a = validation_rows(&base, None).unwrap();
    let b = validation_rows(&dense, None).unwrap();
    assert_eq!(a.len(), b.len());
    let row = |rows: &[erasure::report::figures::ValidationRow], q: &str| {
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
}
