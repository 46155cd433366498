//! One provenance in every output: every command's `--json` carries a top-level
//! `"provenance"` object (command line, version, git commit, seed, resolved scenario TOML), its
//! `scenario_toml` re-loaded gives the same result, and every HDF5 file carries the same record
//! as root attributes. Small scenarios, the built binary, a private temporary directory.

use hdf5::types::VarLenUnicode;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

/// HDF5 opens files without close-on-exec and flocks them: a child forked while this process
/// holds a file open inherits the lock, and the child (or a later one) that opens that file
/// fails with "unable to lock file" (`FORK_GUARD` in cli/tests/cli/job_arrays.rs). The tests here run
/// in parallel threads, so spawning a child (shared) and opening a file in-process (exclusive)
/// never overlap, and each test opens its files only after every child that touches them exited.
static FORK_GUARD: RwLock<()> = RwLock::new(());

fn spawning() -> RwLockReadGuard<'static, ()> {
    FORK_GUARD.read().unwrap_or_else(|e| e.into_inner())
}

fn opening_in_process() -> RwLockWriteGuard<'static, ()> {
    FORK_GUARD.write().unwrap_or_else(|e| e.into_inner())
}

/// A scenario small enough for every command to take well under a second: a short Monte Carlo
/// of 4 stars counting only M > 1e8 M_sun, 2 slow angles over 4 Gyr for the flyby, a 2 x 2 x 2
/// grid and a 2 x 2 map at a loose tolerance. Not the fiducial seed, so the seed check can fail.
const SMALL: &str = r#"
seed = 97531
[subhaloes]
mass_min_msun = 1e8
[ensemble]
stars = 4
duration_gyr = 0.5
output_interval_myr = 250
[flyby]
slow_angles = 2
duration_gyr = 4.0
tolerance = 1e-9
grid_masses = 2
grid_mass_min_msun = 1e6
grid_mass_max_msun = 1e9
grid_impact_parameters = 2
grid_speeds = 2
grid_slow_angles = 1
map_masses = 2
map_scale_radii = 2
[orbits]
stars = 2
"#;

/// Each command with the extra arguments it needs.
const COMMANDS: [&str; 7] = [
    "analytic",
    "run",
    "orbits",
    "flyby",
    "flyby-grid",
    "flyby-map",
    "ferrers-fit",
];

/// Keys that hold where the scenario came from or wall-clock times: the only ones allowed to
/// differ between a run and its re-run from the recorded scenario.
const NOT_REPRODUCED: [&str; 4] = [
    "provenance",
    "scenario_source",
    "seconds_per_perturbed_orbit",
    "wall_seconds",
];

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("erasure-h4-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json_of(command: &str, scenario: &Path, extra: &[&str]) -> Value {
    let _guard = spawning();
    let out = Command::new(env!("CARGO_BIN_EXE_erasure"))
        .arg(command)
        .arg(scenario)
        .arg("--json")
        .args(extra)
        .output()
        .expect("the erasure binary runs");
    assert!(
        out.status.success(),
        "erasure {command} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn without(json: &Value, keys: &[&str]) -> Value {
    let mut v = json.clone();
    for key in keys {
        v.as_object_mut().unwrap().remove(*key);
    }
    v
}

fn text_attr(file: &hdf5::File, name: &str) -> String {
    let a: VarLenUnicode = file
        .attr(name)
        .unwrap_or_else(|e| panic!("no root attribute {name}: {e}"))
        .read_scalar()
        .unwrap();
    a.as_str().to_string()
}

#[test]
fn every_json_carries_the_provenance_and_its_scenario_reproduces_the_result() {
    let dir = tmpdir("provenance");
    let path = dir.join("small.toml");
    std::fs::write(&path, SMALL).unwrap();
    let scenario = erasure::scenario::load(Some(&path)).unwrap();
    for command in COMMANDS {
        let json = json_of(command, &path, &[]);
        let p = &json["provenance"];
        let keys: Vec<&str> = p.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            ["command", "version", "git_commit", "seed", "scenario_toml"],
            "{command}"
        );
        let line = p["command"].as_str().unwrap();
        assert!(
            line.contains(&format!(" {command} ")) && line.contains("small.toml"),
            "{command}: {line}"
        );
        assert_eq!(p["version"], erasure::provenance::VERSION, "{command}");
        assert_eq!(p["git_commit"], env!("ERASURE_GIT_COMMIT"), "{command}");
        assert_eq!(p["seed"], 97531, "{command}");
        let toml = p["scenario_toml"].as_str().unwrap();
        assert_eq!(toml, scenario.resolved_toml(), "{command}");

        // Re-load the recorded scenario: the same result, every number to the bit.
        let again_path = dir.join(format!("{command}-recorded.toml"));
        std::fs::write(&again_path, toml).unwrap();
        let again = json_of(command, &again_path, &[]);
        assert_eq!(
            without(&again, &NOT_REPRODUCED),
            without(&json, &NOT_REPRODUCED),
            "{command}: the recorded scenario gives another result"
        );
        // Control: the comparison can fail. Another seed changes the run (the only command
        // that draws random numbers) and its recorded provenance.
        if command == "run" {
            let other = dir.join("run-other-seed.toml");
            std::fs::write(&other, SMALL.replace("97531", "97532")).unwrap();
            let changed = json_of(command, &other, &[]);
            assert_eq!(changed["provenance"]["seed"], 97532);
            assert_ne!(
                without(&changed, &NOT_REPRODUCED),
                without(&json, &NOT_REPRODUCED)
            );
        }
    }
    // A command-line override is part of the scenario that ran, so the record has it.
    let json = json_of("flyby-grid", &path, &["--geometry", "in_plane"]);
    assert_eq!(json["geometry"], "in_plane");
    let toml = json["provenance"]["scenario_toml"].as_str().unwrap();
    let recorded = erasure::scenario::parse(toml, "<recorded>").unwrap();
    assert_eq!(
        recorded.flyby.geometry,
        erasure::orbit::flyby::Geometry::InPlane
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tiny `[kick_response]` grid (1 x 2 x 1 cells, 3 samples) for the kick-response file.
const TINY_KICK_RESPONSE: &str = "
[kick_response]
masses = 1
impact_parameters = 2
speeds = 1
samples = 3
";

/// Every dataset below `group` (recursively), with its path.
fn datasets(group: &hdf5::Group, out: &mut Vec<(String, hdf5::Dataset)>) {
    for ds in group.datasets().unwrap() {
        out.push((ds.name(), ds));
    }
    for g in group.groups().unwrap() {
        datasets(&g, out);
    }
}

/// The layout convention: every dataset of every kind of HDF5 file the program
/// writes (run, merged run, job-array part, flyby grid and map, kick response) carries a
/// non-empty `units` and `description` attribute, and every file the JSON provenance as root
/// attributes.
#[test]
fn every_hdf5_file_carries_the_provenance_and_the_layout_convention() {
    let dir = tmpdir("provenance-h5");
    let path = dir.join("small.toml");
    std::fs::write(&path, format!("{SMALL}{TINY_KICK_RESPONSE}")).unwrap();
    let h5 = |name: &str| dir.join(format!("{name}.h5"));
    let out_arg = |name: &str| h5(name).to_str().unwrap().to_string();
    // Every child first (each under the spawning guard), then the files, in this process.
    let mut jsons = Vec::new();
    for command in ["run", "flyby-grid", "flyby-map", "kick-response"] {
        let json = json_of(command, &path, &["--out", &out_arg(command)]);
        jsons.push((command, json));
    }
    {
        let _guard = spawning();
        for (range, part) in [("0..2", "part0"), ("2..4", "part1")] {
            let out = Command::new(env!("CARGO_BIN_EXE_erasure"))
                .args(["run", path.to_str().unwrap(), "--star-range", range])
                .args(["--partial", &out_arg(part)])
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let out = Command::new(env!("CARGO_BIN_EXE_erasure"))
            .args(["merge", &out_arg("part0"), &out_arg("part1")])
            .args(["--out", &out_arg("merged")])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    let _guard = opening_in_process();
    for (command, json) in &jsons {
        let p = &json["provenance"];
        let file = hdf5::File::open(h5(command)).unwrap();
        // The same process wrote both, so even the command line is the same.
        for (attr, key) in [
            ("command", "command"),
            ("version", "version"),
            ("git_commit", "git_commit"),
            ("scenario", "scenario_toml"),
        ] {
            assert_eq!(
                text_attr(&file, attr),
                p[key].as_str().unwrap(),
                "{command}: {attr}"
            );
        }
        let seed: u64 = file.attr("seed").unwrap().read_scalar().unwrap();
        assert_eq!(seed, 97531, "{command}");
    }
    let kinds = [
        "run",
        "merged",
        "part0",
        "flyby-grid",
        "flyby-map",
        "kick-response",
    ];
    for kind in kinds {
        let file = hdf5::File::open(h5(kind)).unwrap();
        assert_eq!(text_attr(&file, "version"), erasure::provenance::VERSION);
        let mut all = Vec::new();
        datasets(&file, &mut all);
        assert!(
            all.len() >= 2 || kind == "part0",
            "{kind}: {} datasets",
            all.len()
        );
        for (name, ds) in &all {
            for attr in ["units", "description"] {
                let a: VarLenUnicode = ds
                    .attr(attr)
                    .unwrap_or_else(|e| panic!("{kind}: {name} has no {attr}: {e}"))
                    .read_scalar()
                    .unwrap();
                assert!(
                    !a.as_str().trim().is_empty(),
                    "{kind}: {name}.{attr} is empty"
                );
            }
        }
    }
    // Control: the walk sees nested groups (the run file's datasets all sit in groups), so a
    // dataset without the attributes would be found.
    let run = hdf5::File::open(h5("run")).unwrap();
    let mut all = Vec::new();
    datasets(&run, &mut all);
    assert!(all.iter().any(|(n, _)| n.starts_with("/time_series/")));
    assert!(
        run.member_names()
            .unwrap()
            .iter()
            .all(|n| run.dataset(n).is_err())
    );
    drop(run);
    std::fs::remove_dir_all(&dir).unwrap();
}
