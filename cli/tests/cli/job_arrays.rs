//! Job arrays without MPI: `erasure run --star-range A..B --partial PART.h5`
//! and `erasure merge PART.h5... --out RUN.h5`. The merged run must equal one run bit for bit
//! (every HDF5 dataset and root attribute, and the JSON, provenance's command line aside) for
//! 2 and 3 parts in any argument order; every refusal of `erasure merge` is exercised, each
//! message checked to name the file. Tiny scenarios (7 stars, the default hybrid sampler): the
//! whole file runs in a few seconds.

use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};

use crate::common;
use common::{contents, json_without_command, ok, opening_in_process, refused};

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("jobs", name, SCENARIO)
}

const SCENARIO: &str = r#"
seed = 4242
[subhaloes]
mass_min_msun = 1e8
[ensemble]
stars = 7
duration_gyr = 0.3
output_interval_myr = 100
"#;

fn part(dir: &Path, range: &str, name: &str, extra: &[&str]) {
    let mut args = vec!["run", "s.toml", "--star-range", range, "--partial", name];
    if !extra.contains(&"--threads") {
        args.extend_from_slice(&["--threads", "2"]);
    }
    args.extend_from_slice(extra);
    let text = ok(dir, &args);
    assert!(text.starts_with("part written: stars "), "{text}");
}

#[test]
fn two_and_three_part_merges_equal_one_run_bit_for_bit_in_any_order() {
    let dir = tmpdir("equal");
    let one_json = ok(
        &dir,
        &[
            "run",
            "s.toml",
            "--threads",
            "2",
            "--json",
            "--out",
            "one.h5",
        ],
    );
    let one_table = ok(&dir, &["run", "s.toml", "--threads", "2"]);
    let one = contents(&dir.join("one.h5"));
    assert!(one.len() > 20, "the comparison sees the datasets: {one:?}");

    // Control: the comparison can fail (another seed changes datasets, JSON and the attribute).
    ok(
        &dir,
        &[
            "run",
            "s.toml",
            "--threads",
            "2",
            "--seed",
            "7",
            "--out",
            "seed7.h5",
        ],
    );
    assert_ne!(contents(&dir.join("seed7.h5")), one);

    part(&dir, "0..3", "a0.h5", &[]);
    part(&dir, "3..7", "a1.h5", &[]);
    // three parts, one of them a single star, and one run on 1 thread (threads change no bit)
    part(&dir, "0..2", "b0.h5", &[]);
    part(&dir, "2..3", "b1.h5", &["--threads", "1"]);
    part(&dir, "3..7", "b2.h5", &[]);
    let orders: [&[&str]; 5] = [
        &["a0.h5", "a1.h5"],
        &["a1.h5", "a0.h5"],
        &["b0.h5", "b1.h5", "b2.h5"],
        &["b2.h5", "b0.h5", "b1.h5"],
        &["b1.h5", "b2.h5", "b0.h5"],
    ];
    for (k, parts) in orders.iter().enumerate() {
        let out = format!("merged{k}.h5");
        let mut args = vec!["merge"];
        args.extend_from_slice(parts);
        args.extend_from_slice(&["--out", &out]);
        let mut json_args = args.clone();
        json_args.push("--json");
        let merged_json = ok(&dir, &json_args);
        assert_eq!(
            json_without_command(&merged_json),
            json_without_command(&one_json),
            "{parts:?}"
        );
        assert_eq!(contents(&dir.join(&out)), one, "{parts:?}");
        // the table too, but for the merge's `written:` line (the second write of this --out,
        // so it needs --force: an existing file is never replaced unasked)
        args.push("--force");
        let table = ok(&dir, &args);
        let (body, written) = table.rsplit_once("written: ").unwrap();
        assert_eq!(body, one_table, "{parts:?}");
        assert!(written.starts_with(&out), "{written}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Replace a text root attribute of an HDF5 file (as a forged or foreign part would have it).
fn set_text_attr(path: &Path, name: &str, value: &str) {
    let _guard = opening_in_process();
    let file = hdf5::File::open_rw(path).unwrap();
    file.delete_attr(name).unwrap();
    file.new_attr::<VarLenUnicode>()
        .create(name)
        .unwrap()
        .write_scalar(&value.parse::<VarLenUnicode>().unwrap())
        .unwrap();
}

#[test]
fn merge_refuses_parts_of_different_runs_by_file_name() {
    let dir = tmpdir("refuse");
    part(&dir, "0..3", "p0.h5", &[]);
    part(&dir, "3..7", "p1.h5", &[]);
    // the good pair merges (so each refusal below is the one difference)
    ok(&dir, &["merge", "p0.h5", "p1.h5", "--out", "good.h5"]);

    part(&dir, "3..7", "seed.h5", &["--seed", "1"]);
    let err = refused(&dir, &["merge", "p0.h5", "seed.h5", "--out", "x.h5"]);
    assert!(err.contains("seed.h5") && err.contains("seed"), "{err}");

    part(
        &dir,
        "3..7",
        "scen.h5",
        &["--set", "subhaloes.mass_min_msun=2e8"],
    );
    let err = refused(&dir, &["merge", "p0.h5", "scen.h5", "--out", "x.h5"]);
    assert!(err.contains("scen.h5") && err.contains("scenario"), "{err}");

    for (attr, forged) in [("version", "0.0.0-other"), ("git_commit", "0123abcd")] {
        let name = format!("{attr}.h5");
        std::fs::copy(dir.join("p1.h5"), dir.join(&name)).unwrap();
        set_text_attr(&dir.join(&name), attr, forged);
        let err = refused(&dir, &["merge", "p0.h5", &name, "--out", "x.h5"]);
        assert!(err.contains(&name) && err.contains(forged), "{err}");
    }
    assert!(!dir.join("x.h5").exists(), "no output from a refused merge");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn merge_refuses_overlapping_missing_and_bad_parts() {
    let dir = tmpdir("ranges");
    part(&dir, "0..3", "p0.h5", &[]);
    part(&dir, "3..7", "p1.h5", &[]);
    part(&dir, "2..7", "over.h5", &[]);
    part(&dir, "4..7", "gap.h5", &[]);
    part(&dir, "0..5", "head.h5", &[]);

    let err = refused(&dir, &["merge", "p0.h5", "over.h5", "--out", "x.h5"]);
    assert!(err.contains("over.h5") && err.contains("overlap"), "{err}");
    let err = refused(&dir, &["merge", "p0.h5", "p0.h5", "p1.h5", "--out", "x.h5"]);
    assert!(err.contains("p0.h5") && err.contains("overlap"), "{err}");
    let err = refused(&dir, &["merge", "p0.h5", "gap.h5", "--out", "x.h5"]);
    assert!(
        err.contains("gap.h5") && err.contains("stars 3..4 are in no part"),
        "{err}"
    );
    let err = refused(&dir, &["merge", "p1.h5", "--out", "x.h5"]);
    assert!(err.contains("stars 0..3 are in no part"), "{err}");
    let err = refused(&dir, &["merge", "head.h5", "--out", "x.h5"]);
    assert!(
        err.contains("head.h5") && err.contains("stars 5..7 are in no part"),
        "{err}"
    );

    // an `erasure run --out` file is not a part
    ok(&dir, &["run", "s.toml", "--out", "run.h5"]);
    let err = refused(&dir, &["merge", "p0.h5", "run.h5", "--out", "x.h5"]);
    assert!(
        err.contains("run.h5") && err.contains("not an erasure part"),
        "{err}"
    );

    // a truncated part (an interrupted copy)
    let bytes = std::fs::read(dir.join("p1.h5")).unwrap();
    std::fs::write(dir.join("cut.h5"), &bytes[..bytes.len() / 2]).unwrap();
    let err = refused(&dir, &["merge", "p0.h5", "cut.h5", "--out", "x.h5"]);
    assert!(
        err.contains("cut.h5") && err.contains("not a usable erasure part"),
        "{err}"
    );

    // a corrupted accumulator: one digit changed in its JSON, caught by the CRC
    std::fs::copy(dir.join("p1.h5"), dir.join("flip.h5")).unwrap();
    {
        let _guard = opening_in_process();
        let file = hdf5::File::open_rw(dir.join("flip.h5")).unwrap();
        let ds = file.dataset("accumulator_json").unwrap();
        let json: VarLenUnicode = ds.read_scalar().unwrap();
        let json = json.as_str();
        let at = json.find("\"encounters\":").unwrap() + "\"encounters\":".len();
        let digit = json.as_bytes()[at];
        assert!(digit.is_ascii_digit());
        let other = if digit == b'9' {
            '1'
        } else {
            (digit + 1) as char
        };
        let forged = format!("{}{other}{}", &json[..at], &json[at + 1..]);
        ds.write_scalar(&forged.parse::<VarLenUnicode>().unwrap())
            .unwrap();
    }
    let err = refused(&dir, &["merge", "p0.h5", "flip.h5", "--out", "x.h5"]);
    assert!(
        err.contains("flip.h5") && err.contains("corrupted"),
        "{err}"
    );

    // --out may not replace one of the parts
    let err = refused(&dir, &["merge", "p0.h5", "p1.h5", "--out", "p1.h5"]);
    assert!(
        err.contains("p1.h5") && err.contains("is the part"),
        "{err}"
    );
    assert_eq!(std::fs::read(dir.join("p1.h5")).unwrap(), bytes);
    assert!(!dir.join("x.h5").exists(), "no output from a refused merge");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn star_range_is_validated_against_the_ensemble() {
    let dir = tmpdir("range");
    for range in ["3..3", "4..2", "0..8"] {
        let err = refused(
            &dir,
            &["run", "s.toml", "--star-range", range, "--partial", "p.h5"],
        );
        assert!(
            err.contains(&format!("--star-range {range}")) && err.contains("stars = 7"),
            "{err}"
        );
    }
    let err = refused(
        &dir,
        &["run", "s.toml", "--star-range", "a..2", "--partial", "p.h5"],
    );
    assert!(
        err.contains("--star-range") && err.contains("star index"),
        "{err}"
    );
    // the flags go together, and a part prints no table, so no --json or --out
    let err = refused(&dir, &["run", "s.toml", "--star-range", "0..2"]);
    assert!(err.contains("--partial"), "{err}");
    let err = refused(
        &dir,
        &[
            "run",
            "s.toml",
            "--star-range",
            "0..2",
            "--partial",
            "p.h5",
            "--json",
        ],
    );
    assert!(err.contains("--json"), "{err}");
    assert!(!dir.join("p.h5").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
