//! The flyby commands end to end: `erasure flyby --json` on the embedded scenario prints the
//! issue's object, and `flyby-grid` writes an HDF5 file with provenance and units.

use std::process::Command;

fn erasure() -> Command {
    Command::new(env!("CARGO_BIN_EXE_erasure"))
}

#[test]
fn flyby_json_on_the_embedded_scenario_has_one_entry_per_slow_angle_and_delay() {
    let out = erasure().args(["flyby", "--json"]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["slow_angles"].as_array().unwrap();
    assert_eq!(rows.len(), 8, "default slow_angles = 8");
    for row in rows {
        assert_eq!(row["delta_lz_sim_kpc_km_s"].as_array().unwrap().len(), 6);
        for key in [
            "relative_speed_km_s",
            "delta_lz_impulse_kpc_km_s",
            "delta_i_over_width",
            "jacobi_before_km2_s2",
            "jacobi_after_km2_s2",
            "slow_angle_at_encounter_rad",
        ] {
            assert!(row[key].as_f64().unwrap().is_finite(), "{key}");
        }
        // Vertical encounter: |u| = sqrt(|w|^2 + v_star^2) >= v_star (docs/design.md 2.6).
        assert!(row["relative_speed_km_s"].as_f64().unwrap() >= 200.0);
    }
    let u = &v["unperturbed"];
    assert!(u["libration_period_gyr"].as_f64().unwrap() > 0.5);
    assert!(u["libration_amplitude_lz_kpc_km_s"].as_f64().unwrap() > 0.0);
    assert!(u["jacobi_relative_error"].as_f64().unwrap() < 1e-9);
}

#[test]
fn flyby_grid_writes_hdf5_with_provenance_and_units_on_every_dataset() {
    let dir = std::env::temp_dir().join(format!("erasure_h4_grid_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("tiny.toml");
    std::fs::write(
        &scenario,
        "[flyby]\ngrid_masses = 2\ngrid_mass_min_msun = 1e6\ngrid_mass_max_msun = 1e9\n\
         grid_impact_parameters = 2\ngrid_speeds = 2\ngrid_slow_angles = 1\ntolerance = 1e-9\n",
    )
    .unwrap();
    let h5 = dir.join("grid.h5");
    let out = erasure()
        .args([
            "flyby-grid",
            scenario.to_str().unwrap(),
            "--out",
            h5.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["r2_per_mass"].as_array().unwrap().len(), 2);

    let _guard = crate::common::opening_in_process();
    let file = hdf5::File::open(&h5).unwrap();
    for attr in [
        "scenario",
        "version",
        "git_commit",
        "command",
        "geometry",
        "bar",
    ] {
        let a: hdf5::types::VarLenUnicode = file.attr(attr).unwrap().read_scalar().unwrap();
        assert!(!a.as_str().is_empty(), "{attr}");
    }
    let _seed: u64 = file.attr("seed").unwrap().read_scalar().unwrap();
    let names = file.member_names().unwrap();
    assert!(
        names.contains(&"delta_lz_sim_kpc_km_s".to_string()),
        "{names:?}"
    );
    for name in names {
        let ds = file.dataset(&name).unwrap();
        let units: hdf5::types::VarLenUnicode = ds.attr("units").unwrap().read_scalar().unwrap();
        assert!(!units.as_str().is_empty(), "{name}");
    }
    let sim: Vec<f64> = file
        .dataset("delta_lz_sim_kpc_km_s")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(sim.len(), 2 * 2 * 2 * 6);
    // The resolved scenario round-trips: it records the grid it ran.
    let toml: hdf5::types::VarLenUnicode = file.attr("scenario").unwrap().read_scalar().unwrap();
    assert!(toml.as_str().contains("grid_masses = 2"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn flyby_map_json_gives_one_ratio_per_mass_and_scale_radius() {
    let dir = std::env::temp_dir().join(format!("erasure_h4_map_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("map.toml");
    std::fs::write(
        &scenario,
        "[flyby]\nmap_masses = 3\nmap_scale_radii = 2\ngrid_slow_angles = 1\ntolerance = 1e-9\n",
    )
    .unwrap();
    let h5 = dir.join("map.h5");
    let out = erasure()
        .args([
            "flyby-map",
            scenario.to_str().unwrap(),
            "--json",
            "--out",
            h5.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["delta_i_over_width"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    // At fixed r_s the kick grows with mass (b = r_s fixed too): each column increases.
    for j in 0..2 {
        let col: Vec<f64> = rows.iter().map(|r| r[j].as_f64().unwrap()).collect();
        assert!(col.windows(2).all(|w| w[1] > w[0]), "{col:?}");
    }
    // The HDF5 file holds the same numbers, with units.
    let _guard = crate::common::opening_in_process();
    let file = hdf5::File::open(&h5).unwrap();
    let ds = file.dataset("delta_i_over_width").unwrap();
    let units: hdf5::types::VarLenUnicode = ds.attr("units").unwrap().read_scalar().unwrap();
    assert_eq!(units.as_str(), "1");
    let stored: Vec<f64> = ds.read_raw().unwrap();
    let printed: Vec<f64> = rows
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    assert_eq!(stored, printed);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ferrers_fit_prints_its_parameters_and_residual() {
    let out = erasure().args(["ferrers-fit", "--json"]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mass = v["fitted"]["ferrers_mass_msun"].as_f64().unwrap();
    let a = v["fitted"]["ferrers_semi_major_axis_kpc"].as_f64().unwrap();
    // A bar of a few 1e9 M_sun and a few kpc, as the authors' 10^9.15 M_sun and 3.5 kpc.
    assert!(
        (1e8..1e11).contains(&mass) && (1.0..10.0).contains(&a),
        "{mass} {a}"
    );
    let res = v["relative_rms_residual"].as_f64().unwrap();
    assert!(res.is_finite() && res < 0.5, "{res}");
    assert_eq!(v["bars"].as_array().unwrap().len(), 3);
}

#[test]
fn flyby_grid_without_out_leaves_the_working_directory_unchanged() {
    let dir = std::env::temp_dir().join(format!("erasure_h4_no_out_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("tiny.toml"),
        "[flyby]\ngrid_masses = 1\ngrid_mass_min_msun = 1e6\ngrid_mass_max_msun = 1e6\n\
         grid_impact_parameters = 2\ngrid_speeds = 2\ngrid_slow_angles = 1\ntolerance = 1e-9\n",
    )
    .unwrap();
    let listing = || {
        let mut names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        names
    };
    let before = listing();
    let out = erasure()
        .current_dir(&dir)
        .args(["flyby-grid", "tiny.toml"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("R^2"));
    assert_eq!(listing(), before, "flyby-grid wrote a file without --out");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn flyby_map_refuses_to_write_over_its_own_scenario() {
    let dir = std::env::temp_dir().join(format!("erasure_h4_map_self_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("map.toml");
    let text =
        "[flyby]\nmap_masses = 2\nmap_scale_radii = 2\ngrid_slow_angles = 1\ntolerance = 1e-9\n";
    std::fs::write(&scenario, text).unwrap();
    let path = scenario.to_str().unwrap();
    let out = erasure()
        .args(["flyby-map", path, "--out", path])
        .output()
        .unwrap();
    assert!(!out.status.success());
    // Refused up front, before the orbits: no results were computed and printed.
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("scenario file"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read_to_string(&scenario).unwrap(), text);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `kick-response --direct 8 --json` on a tiny, fast set-up (b_max 0.5 kpc, fast subhaloes)
/// runs and prints both frames' direct estimates and the share table, with finite values.
#[test]
fn kick_response_direct_json_has_both_frames_and_the_shares() {
    let out = erasure()
        .args([
            "kick-response",
            "--direct",
            "8",
            "--json",
            "--set",
            "subhaloes.max_impact_parameter_kpc=0.5",
            "--set",
            "subhaloes.velocity_dispersion_km_s=20000",
            "--set",
            "kick_response.impact_parameter_min_kpc=0.1",
            "--set",
            "kick_response.impact_parameters=2",
            "--set",
            "kick_response.speeds=2",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["encounters"].as_u64(), Some(8));
    for key in [
        "d_impulse_kpc2_km2_s2_per_gyr",
        "d_tidal_kpc2_km2_s2_per_gyr",
        "impulse_fraction_outside_masses",
    ] {
        assert!(v[key].as_f64().unwrap().is_finite(), "{key}");
    }
    for frame in ["inertial", "galactic_centre"] {
        let f = &v[frame];
        for key in [
            "d_calibrated_kpc2_km2_s2_per_gyr",
            "d_calibrated_all_masses_kpc2_km2_s2_per_gyr",
            "d_impulse_sampled_kpc2_km2_s2_per_gyr",
            "response",
            "mean_measured_impulse_over_model",
        ] {
            assert!(
                f[key]["value"].as_f64().unwrap().is_finite(),
                "{frame}.{key}"
            );
            assert!(f[key]["error"].as_f64().unwrap() >= 0.0, "{frame}.{key}");
        }
        // 8 terms are too few for a tail index over the largest 10
        let tail = &f["tail"];
        assert_eq!(tail["largest"].as_u64(), Some(10), "{frame}");
        assert!(tail["index"].is_null(), "{frame}");
        let share = tail["share_of_largest_tenth_percent"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&share), "{frame}: {share}");
    }
    let shares = v["shares"].as_array().unwrap();
    let n: u64 = shares
        .iter()
        .map(|b| b["encounters"].as_u64().unwrap())
        .sum();
    assert_eq!(n, 8, "every encounter in one bin");
    assert!(v["provenance"].is_object());
}

#[test]
fn orbits_json_is_the_same_on_one_and_two_threads_and_its_file_has_provenance() {
    // Three stars through the default population over 0.5 Gyr (~100 encounters each).
    let dir = std::env::temp_dir().join(format!("erasure_orbits_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let h5 = dir.join("orbits.h5");
    let run = |threads: &str, out: Option<&std::path::Path>| {
        let mut cmd = erasure();
        cmd.args([
            "orbits",
            "--stars",
            "3",
            "--set",
            "ensemble.duration_gyr=0.5",
            "--threads",
            threads,
            "--json",
        ]);
        if let Some(out) = out {
            cmd.args(["--out", out.to_str().unwrap()]);
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["provenance"]["command"] = serde_json::Value::Null;
        v
    };
    let one = run("1", Some(&h5));
    let two = run("2", None);
    assert_eq!(one, two);
    let rows = one["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "output times 0.25 and 0.5 Gyr");
    assert!(one["encounters_per_star"].as_f64().unwrap() > 50.0);
    assert_eq!(one["stars"].as_u64(), Some(3));
    // the file: provenance, units on every dataset, and no overwrite unasked
    let file = hdf5::File::open(&h5).unwrap();
    for attr in ["command", "version", "git_commit", "scenario", "frame"] {
        assert!(file.attr(attr).is_ok(), "{attr}");
    }
    for name in file.member_names().unwrap() {
        let d = file.dataset(&name).unwrap();
        assert!(
            d.attr("units").is_ok() && d.attr("description").is_ok(),
            "{name}"
        );
    }
    let escaped: Vec<f64> = file.dataset("escaped").unwrap().read_raw().unwrap();
    assert_eq!(escaped.len(), 2);
    drop(file);
    let again = erasure()
        .args([
            "orbits",
            "--stars",
            "1",
            "--set",
            "ensemble.duration_gyr=0.1",
            "--out",
        ])
        .arg(&h5)
        .output()
        .unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    std::fs::remove_dir_all(&dir).unwrap();
}
