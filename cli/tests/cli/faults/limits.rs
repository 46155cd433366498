//! Faults from the size of the request and the machine's limits: sizes too large to hold,
//! thread and star counts checked and capped, values that would give NaN, resource limits
//! (`ulimit -f`, `-v`, `-d`) named before the run.

use super::*;

#[test]
fn huge_sizes_are_refused_before_any_work() {
    let dir = workdir();
    let cases: [(&str, &[&str]); 6] = [
        (
            "[ensemble]\nstars = 1000000000000000\n",
            &["ensemble.stars", "1e13"],
        ),
        (
            "[ensemble]\nduration_gyr = 1e9\n",
            &["ensemble.duration_gyr", "output times"],
        ),
        (
            "[ensemble]\noutput_interval_myr = 1e-9\n",
            &["ensemble.output_interval_myr"],
        ),
        (
            "[ensemble]\nsteps_per_libration = 18446744073709551615\n",
            &["ensemble.steps_per_libration", "1048576"],
        ),
        (
            "[flyby]\ngrid_masses = 100000\ngrid_impact_parameters = 100000\ngrid_speeds = 100000\n",
            &["flyby.grid_masses", "perturbed orbits"],
        ),
        (
            "[subhaloes]\nvelocity_dispersion_km_s = 1e-300\n",
            &["velocity_dispersion_km_s"],
        ),
    ];
    for (text, words) in cases {
        std::fs::write(dir.path().join("h.toml"), text).unwrap();
        let started = Instant::now();
        let out = erasure(dir.path(), &["run", "h.toml"]);
        assert_refused(&out, words);
        // Refused at validation, in milliseconds; 5 s leaves room for a loaded machine (the
        // defects were an allocation abort and runs that never end).
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{text}: {:?}",
            started.elapsed()
        );
    }
    let out = erasure(dir.path(), &["run", "--stars", "1000000000000000"]);
    assert_refused(&out, &["--stars", "ensemble.stars"]);
    // /dev/zero is read up to the 4 MiB limit, not into the memory.
    let out = erasure(dir.path(), &["analytic", "/dev/zero"]);
    assert_refused(&out, &["/dev/zero", "4 MiB"]);
}

#[test]
fn thread_and_star_flags_are_checked_and_capped() {
    let dir = workdir();
    for (flag, value) in [
        ("--threads", "-1"),
        ("--stars", "-3"),
        ("--threads", "0"),
        ("--stars", "0"),
    ] {
        let out = erasure(dir.path(), &["run", "s.toml", flag, value]);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        assert!(
            stderr(&out).contains(flag),
            "{flag} {value}: {}",
            stderr(&out)
        );
    }
    let cores = std::thread::available_parallelism().unwrap().get();
    let out = erasure(dir.path(), &["run", "s.toml", "--threads", "10000"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains(&format!("using {cores}")),
        "{}",
        stderr(&out)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains(&format!("{cores} threads")), "{table}");
}

#[test]
fn values_that_would_give_nan_are_refused_naming_the_key() {
    let dir = workdir();
    for (key, value) in [
        ("einasto_alpha", "0.01"),
        ("mass_max_msun", "1e300"),
        ("mass_function_slope", "1e6"),
        ("scale_radius_factor", "1e-300"),
        ("velocity_dispersion_km_s", "1e-300"),
        ("mass_min_msun", "5e-324"),
    ] {
        std::fs::write(
            dir.path().join("n.toml"),
            format!("[subhaloes]\n{key} = {value}\n"),
        )
        .unwrap();
        for command in ["analytic", "run"] {
            let started = Instant::now();
            let out = erasure(dir.path(), &[command, "n.toml", "--json"]);
            assert_refused(&out, &[&format!("subhaloes.{key}")]);
            assert!(
                out.stdout.is_empty(),
                "{command} {key}: printed {:?}",
                out.stdout.len()
            );
            // Refused at validation (the defects: NaN results, or hours of quadrature).
            assert!(
                started.elapsed() < Duration::from_secs(5),
                "{key}: {:?}",
                started.elapsed()
            );
        }
    }
}

#[test]
fn causes_are_not_repeated() {
    let dir = workdir();
    let out = erasure(dir.path(), &["analytic", "missing.toml"]);
    assert_refused(&out, &["missing.toml", "No such file"]);
    let err = stderr(&out);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

/// `erasure ARGS` under `sh -c "ulimit LIMIT; ..."` in `dir` (a resource limit for the child
/// only).
fn erasure_limited(dir: &Path, limit: &str, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit {limit} && exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs")
}

#[test]
fn a_file_size_limit_is_named_and_leaves_the_old_file_and_no_temporary() {
    let dir = workdir();
    std::fs::write(dir.path().join("old.h5"), b"old contents").unwrap();
    let before = listing(dir.path());
    // 10 kB: below the 2-star run file's 36 kB estimate, so refused before the run
    let out = erasure_limited(
        dir.path(),
        "-f 10",
        &["run", "s.toml", "--out", "old.h5", "--force"],
    );
    assert_refused(&out, &["old.h5", "file-size limit", "ulimit -f"]);
    assert_eq!(
        listing(dir.path()),
        before,
        "the old file or a temporary file changed"
    );
}

#[test]
fn a_memory_limit_is_named_before_the_run_instead_of_an_abort() {
    let dir = workdir();
    let args = [
        "run",
        "--stars",
        "300000",
        "--set",
        "ensemble.duration_gyr=0.1",
        "--threads",
        "1",
        "--checkpoint",
        "c.h5",
        "--checkpoint-every-gyr",
        "1",
    ];
    // the lower limit leaves the loader room for the binary and its libraries (the debug binary
    // and its shared libraries map about 43 MB before main), so the refusal, not the loader,
    // answers it
    for limit in ["-v 120000", "-v 60000"] {
        let before = listing(dir.path());
        let out = erasure_limited(dir.path(), limit, &args);
        assert_refused(
            &out,
            &["RLIMIT_AS (ulimit -v)", "this process already maps"],
        );
        assert!(
            !stderr(&out).contains("memory allocation of"),
            "{}",
            stderr(&out)
        );
        assert_eq!(listing(dir.path()), before, "ulimit {limit} left a file");
    }
}
