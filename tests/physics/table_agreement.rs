//! The shipped response tables against the direct estimates of the calibrated D_II: for each
//! host with both (`data/kick_response_HOST.json`, `data/direct_calibration_HOST.json`, the
//! `kick-response --json` and `kick-response --direct N --json` outputs of one scenario, made by
//! `validation/kick_tables.sh`), the table folded over the direct estimate's masses
//! (`report::table_fold`) equals the direct estimate within 2 combined standard errors, in both
//! frames. The fold is recomputed here from the table, so a change of the fold or of the table
//! that moves it is caught; and it must be the fold the table's own file printed.
//!
//! The two frames' errors are not alike. The fixed-centre terms of the direct estimate have a
//! finite variance (Hill tail index above 2), so its standard error is one. The Galactic-centre
//! terms do not (index below 2: a few encounters through the inner Galaxy carry a large share),
//! so that frame's standard error understates its error and agreement within 2 of them is the
//! stricter test; the tail indices are checked too, so a change that made the Galactic-centre
//! tail light, or the fixed-centre one heavy, would be seen here.

use erasure::report::kick_response::fold_values_of;
use erasure::subhalo::response::ResponseTable;

const PAIRS: [(&str, &str, &str); 1] = [(
    "analytic",
    include_str!("../../data/kick_response_analytic.json"),
    include_str!("../../data/direct_calibration_analytic.json"),
)];

#[test]
fn shipped_tables_agree_with_the_direct_estimates_in_both_frames() {
    for (host, table_json, direct_json) in PAIRS {
        let t: serde_json::Value = serde_json::from_str(table_json).unwrap();
        let d: serde_json::Value = serde_json::from_str(direct_json).unwrap();
        let toml = t["provenance"]["scenario_toml"].as_str().unwrap();
        assert_eq!(
            toml,
            d["provenance"]["scenario_toml"].as_str().unwrap(),
            "{host}: the table and the direct estimate come from different scenarios"
        );
        let s = erasure::scenario::parse(toml, host).unwrap();
        let table: ResponseTable = serde_json::from_value(t["table"].clone()).unwrap();
        table.check().unwrap();
        let [fixed, centre] = fold_values_of(&s, &table).unwrap();
        for key in ["mass_min_msun", "mass_max_msun"] {
            assert_eq!(t["fold"][key], d[key], "{host}: mass ranges");
        }
        for (frame, f) in [("inertial", &fixed), ("galactic_centre", &centre)] {
            let printed = &t["fold"][frame];
            for key in [
                "d_calibrated_kpc2_km2_s2_per_gyr",
                "d_calibrated_error_kpc2_km2_s2_per_gyr",
            ] {
                let value = match key {
                    "d_calibrated_kpc2_km2_s2_per_gyr" => f.d_calibrated_kpc2_km2_s2_per_gyr,
                    _ => f.d_calibrated_error_kpc2_km2_s2_per_gyr,
                };
                assert_eq!(
                    value,
                    printed[key].as_f64().unwrap(),
                    "{host} {frame}: {key} is not the one the table's file printed"
                );
            }
            let direct = &d[frame]["d_calibrated_kpc2_km2_s2_per_gyr"];
            let (dv, de) = (
                direct["value"].as_f64().unwrap(),
                direct["error"].as_f64().unwrap(),
            );
            let (tv, te) = (
                f.d_calibrated_kpc2_km2_s2_per_gyr,
                f.d_calibrated_error_kpc2_km2_s2_per_gyr,
            );
            let sigma = de.hypot(te);
            assert!(
                sigma > 0.0 && sigma < 0.5 * dv,
                "{host} {frame}: no power ({sigma} vs {dv})"
            );
            assert!(
                (tv - dv).abs() < 2.0 * sigma,
                "{host} {frame}: table {tv:.3} +- {te:.3} vs direct {dv:.3} +- {de:.3}"
            );
            // the tails (module docs): 2 of the index's own standard errors from 2
            let tail = &d[frame]["tail"];
            let (index, error) = (
                tail["index"].as_f64().unwrap(),
                tail["index_error"].as_f64().unwrap(),
            );
            if frame == "inertial" {
                assert!(
                    index - 2.0 * error > 2.0,
                    "{host} {frame}: {index} +- {error}"
                );
            } else {
                assert!(
                    index + 2.0 * error < 2.0,
                    "{host} {frame}: {index} +- {error}"
                );
            }
        }
    }
}
