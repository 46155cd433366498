//! Records the git commit in the binary (ERASURE_GIT_COMMIT) for output provenance; `main`
//! hands it to the library (`erasure::provenance::record_git_commit`). Only this package has
//! a build script, so a new commit rebuilds the command line, not the library.
use std::process::Command;

fn main() {
    let run = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = run(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".to_string());
    let dirty =
        run(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    let value = if dirty && commit != "unknown" {
        format!("{commit}-dirty")
    } else {
        commit
    };
    println!("cargo:rustc-env=ERASURE_GIT_COMMIT={value}");
    // The git directory wherever it is (a worktree's .git is a file naming it): HEAD moves on
    // checkout and commit, the index on staging, refs on commit.
    if let Some(git_dir) = run(&["rev-parse", "--absolute-git-dir"]) {
        for name in ["HEAD", "index", "refs", "packed-refs"] {
            println!("cargo:rerun-if-changed={git_dir}/{name}");
        }
    }
    if let Some(common) = run(&["rev-parse", "--path-format=absolute", "--git-common-dir"]) {
        println!("cargo:rerun-if-changed={common}/refs");
        println!("cargo:rerun-if-changed={common}/packed-refs");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
