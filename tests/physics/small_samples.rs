//! Legitimate small samples (1, 2, 3 stars; a rare-event run in which no star escapes) give no
//! NaN or infinity anywhere: each statistic the sample does not define is "not available" with
//! its reason, in the typed report (`Stat`), in the JSON (null and `<key>_na_reason`), in the
//! text table ("n/a (1 star)") and in the HDF5 file (NaN, with the dataset's description saying
//! when).

use erasure::montecarlo::statistics::{Counted, Estimate, NotAvailable, Stat};
use erasure::montecarlo::summary::RunSummary;
use erasure::output::run_json::run_json;
use erasure::output::run_table::run_text;
use erasure::report::rare::{RareEventsReport, rare_events};
use erasure::report::run::{run_scenario, setup};
use erasure::scenario::{Scenario, parse};
use serde_json::Value;

/// The fiducial model for a short run of `stars` stars (0.5 Gyr, 2 outputs).
fn scenario(stars: u64) -> Scenario {
    parse(
        &format!("[ensemble]\nstars = {stars}\nduration_gyr = 0.5\noutput_interval_myr = 250\n"),
        "small.toml",
    )
    .unwrap()
}

fn run(s: &Scenario) -> RunSummary {
    run_scenario(&setup(s).unwrap(), Some(1), false, &|| {})
        .unwrap()
        .summary
}

/// Every number in `v` is finite (serde_json holds no NaN, so this guards against a writer that
/// would print one as text), and every null has a reason beside it unless its key is one whose
/// null means "does not apply to this run" (documented in `output::run_json`).
fn assert_nulls_have_reasons(v: &Value, path: &str) {
    const NOT_APPLICABLE: &[&str] = &[
        "predicted_escaped_fraction_libration",
        "d_ii_analytic_tidal_quadrature_error_kpc2_km2_s2_per_gyr",
        "largest_kick",
        "hybrid",
        "strong_set_radius_kpc",
    ];
    match v {
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "{path}: {n}"),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| assert_nulls_have_reasons(x, &format!("{path}[{i}]"))),
        Value::Object(o) => {
            for (key, x) in o {
                // the scenario record: keys, not statistics (an absent optional key is null)
                if key == "scenario" {
                    continue;
                }
                let here = format!("{path}.{key}");
                assert_nulls_have_reasons(x, &here);
                if key.ends_with("_na_reason") || NOT_APPLICABLE.contains(&key.as_str()) {
                    continue;
                }
                let reason = o.get(&format!("{key}_na_reason"));
                let nulls: Vec<usize> = match x {
                    Value::Null => vec![usize::MAX],
                    Value::Array(a) => (0..a.len()).filter(|&i| a[i].is_null()).collect(),
                    _ => vec![],
                };
                for i in nulls {
                    let r = if i == usize::MAX {
                        reason
                    } else {
                        reason.and_then(|r| r.get(i))
                    };
                    assert!(
                        r.is_some_and(|r| r.as_str().is_some_and(|s| !s.is_empty())),
                        "{here}: null without a reason"
                    );
                }
            }
        }
        _ => {}
    }
}

fn assert_stat_finite(s: Stat, what: &str) {
    if let Ok(x) = s {
        assert!(x.is_finite(), "{what}: {x}");
    }
}

fn assert_estimate_finite(e: &Estimate, what: &str) {
    assert!(e.value.is_finite(), "{what}: {}", e.value);
    assert_stat_finite(e.stderr, what);
}

/// The typed report: every value finite, every statistic finite or not available.
fn assert_summary_finite(s: &RunSummary) {
    for p in &s.series {
        assert_estimate_finite(&p.delta_i_rms, "delta_i_rms");
        assert_estimate_finite(&p.diffusion, "diffusion");
        assert_estimate_finite(&p.escaped, "escaped");
        assert_estimate_finite(&p.untrapped, "untrapped");
        for i in [p.escaped_ci68, p.untrapped_ci68]
            .into_iter()
            .chain(p.diffusion_ci68.ok())
        {
            assert!(i.lo.is_finite() && i.hi.is_finite(), "{i:?}");
        }
    }
    for b in &s.bins {
        if let Ok(d) = &b.d_measured {
            assert_estimate_finite(d, "bin D");
        }
        if let Ok(k) = &b.excess_kurtosis {
            assert_estimate_finite(k, "bin kurtosis");
        }
        assert_stat_finite(b.d_measured_degrees_of_freedom, "bin nu");
        if let Ok(i) = b.d_measured_ci68 {
            assert!(i.lo.is_finite() && i.hi.is_finite(), "{i:?}");
        }
    }
    if let Ok(share) = &s.single_kick_escape_share {
        assert_estimate_finite(share, "single-kick share");
    }
}

fn assert_text_has_no_nan(text: &str) {
    for bad in ["NaN", "inf"] {
        assert!(!text.contains(bad), "{bad} in\n{text}");
    }
}

#[test]
fn runs_of_one_two_and_three_stars_report_no_nan_and_name_what_is_not_available() {
    for stars in [1u64, 2, 3] {
        let s = scenario(stars);
        let summary = run(&s);
        assert_eq!(summary.stars, stars);
        assert_summary_finite(&summary);
        let one_star = NotAvailable::too_few(1, 2, Counted::Stars);
        for p in &summary.series {
            if stars == 1 {
                assert_eq!(p.diffusion.stderr, Err(one_star));
                assert_eq!(p.delta_i_rms.stderr, Err(one_star));
            } else if p.delta_i_rms.value > 0.0 {
                assert!(p.delta_i_rms.stderr.is_ok() && p.diffusion.stderr.is_ok());
            }
        }
        for b in &summary.bins {
            assert_eq!(
                b.excess_kurtosis,
                Err(NotAvailable::too_few(stars, 4, Counted::Stars)),
                "a kurtosis needs 4 stars"
            );
            if stars == 1 {
                assert_eq!(b.d_measured.unwrap().stderr, Err(one_star));
            }
        }
        let json = run_json(&summary, 1, s.resolved_json());
        assert_nulls_have_reasons(&json, "run");
        let bin = &json["mass_bins"][0];
        assert_eq!(bin["kick_sum_excess_kurtosis"], Value::Null);
        assert_eq!(bin["kick_sum_excess_kurtosis_na_reason"], "< 4 stars");
        assert_eq!(
            bin["kick_sum_excess_kurtosis_stderr_na_reason"],
            "< 4 stars"
        );
        let text = run_text(&summary, &s, 1);
        assert_text_has_no_nan(&text);
        assert!(text.contains("n/a (< 4 stars)"), "{text}");
        if stars == 1 {
            assert_eq!(json["delta_i_rms_stderr_kpc_km_s_na_reason"][0], "1 star");
            assert!(text.contains("n/a (1 star)"), "{text}");
        }
        if summary.single_kick_escape_share.is_err() {
            assert_eq!(json["single_kick_escape_share_na_reason"], "0 escapes");
            assert!(text.contains("n/a (0 escapes)"), "{text}");
        }
    }
}

#[test]
fn a_run_file_of_one_star_documents_its_nan_in_the_description() {
    let s = scenario(1);
    let summary = run(&s);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.h5");
    erasure::output::hdf5::write_run(&path, &summary, None, &s.resolved_toml()).unwrap();
    let file = hdf5::File::open(&path).unwrap();
    for name in [
        "time_series/delta_i_rms_stderr_kpc_km_s",
        "time_series/d_ii_measured_stderr_kpc2_km2_s2_per_gyr",
        "mass_bins/kick_sum_excess_kurtosis",
        "mass_bins/kick_sum_excess_kurtosis_stderr",
        "mass_bins/d_ii_measured_stderr_kpc2_km2_s2_per_gyr",
    ] {
        let ds = file.dataset(name).unwrap();
        let values: Vec<f64> = ds.read_raw().unwrap();
        assert!(values.iter().all(|x| x.is_nan()), "{name}: {values:?}");
        let d: hdf5::types::VarLenUnicode = ds.attr("description").unwrap().read_scalar().unwrap();
        assert!(d.as_str().contains("NaN where"), "{name}: {}", d.as_str());
    }
}

/// A rare-event run in which no star escapes (3 stars, 10 Myr, only k = 0): the recombination's
/// z-score divides by a sigma of 0, so it is not available, for "0 escapes".
fn no_escape_rare_run() -> (Scenario, RunSummary, RareEventsReport) {
    let s = parse(
        "[ensemble]\nstars = 3\nduration_gyr = 0.01\nweak_kick_limit = 0.005\n\
         [rare_events]\nk = [0]\n",
        "rare-small.toml",
    )
    .unwrap();
    let setup = setup(&s).unwrap();
    let summary = run_scenario(&setup, Some(1), false, &|| {})
        .unwrap()
        .summary;
    let config = s.rare_events.clone().unwrap();
    let report = rare_events(&setup, &config, &summary, Some(1), &|| {}).unwrap();
    (s, summary, report)
}

#[test]
fn a_rare_event_run_without_escapes_gives_its_z_score_as_not_available() {
    let (s, summary, r) = no_escape_rare_run();
    assert!(summary.series.iter().all(|p| p.escaped.value == 0.0));
    assert!(r.recombined_escaped_fraction.iter().all(|&p| p == 0.0));
    let zero_escapes = NotAvailable::too_few(0, 1, Counted::Escapes);
    assert!(!r.recombined_minus_unconditioned_over_stderr.is_empty());
    for z in &r.recombined_minus_unconditioned_over_stderr {
        assert_eq!(*z, Err(zero_escapes));
    }
    for v in [
        &r.recombined_escaped_fraction_stderr,
        &r.recombined_untrapped_fraction_stderr,
        &r.unconditioned_escaped_fraction_stderr,
    ] {
        v.iter().for_each(|&e| assert_stat_finite(e, "rare stderr"));
    }
    let json = serde_json::to_value(&r).unwrap();
    assert_nulls_have_reasons(&json, "rare_events");
    assert_eq!(
        json["recombined_minus_unconditioned_over_stderr_na_reason"][0],
        "0 escapes"
    );
    let text = erasure::output::rare_events::table(&r);
    assert_text_has_no_nan(&text);
    assert!(text.contains("n/a (0 escapes)"), "{text}");
    assert_text_has_no_nan(&run_text(&summary, &s, 1));
}
