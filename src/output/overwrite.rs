//! The one overwrite policy of every command that writes a file (`run --out`, `--partial`,
//! `--checkpoint`, `merge --out`, `scan --out`, `flyby-grid`/`flyby-map`/`kick-response --out`,
//! `resume` writing its run's `--out`, `figures --out DIR`): a user's files are never replaced
//! unasked.
//!
//! - **Nothing there**: the file is written.
//! - **An existing file** is refused, before any computation, unless the command was given
//!   `--force` ([`allow_replacing`]); with it the file is replaced (atomically,
//!   `output::h5file`).
//! - **A file erasure recognises** is never replaced by a different kind of output, even with
//!   `--force`: a checkpoint (root attribute `kind` = "erasure run checkpoint"), a job-array
//!   part (`kind` = "erasure run part"), and a scenario (the file this command read, or any
//!   `*.toml`: erasure writes no TOML, so such a name is a scenario or another program's
//!   input). Each holds work or input that the new output does not contain; the refusal names
//!   what the file is.
//! - **A checkpointed run replaces its own checkpoint** at every save without `--force`: when
//!   it started it checked that the file there is its own checkpoint
//!   (`drive::checkpointed::start`), and its saves must replace it to be of any use.
//!
//! `--force` is a process-wide setting because every command has at most one such flag and
//! sets it once, before it checks any output; the writers then all apply the same rule.

use crate::output::checkpoint::CHECKPOINT_KIND;
use crate::output::h5file;
use crate::output::orbit_checkpoint::ORBIT_CHECKPOINT_KIND;
use crate::output::partial::PART_KIND;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

static FORCE: AtomicBool = AtomicBool::new(false);

/// The command's `--force`: from now on an existing file that is not of a recognised other
/// kind may be replaced (module docs).
pub fn allow_replacing(force: bool) {
    FORCE.store(force, Ordering::SeqCst);
}

/// What a writer is about to write, as far as the policy cares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// A checkpoint of a run (`run --checkpoint`).
    Checkpoint,
    /// A job-array part (`run --partial`).
    Part,
    /// Any other output: a run, merged run, scan, flyby or kick-response file, a figure.
    Result,
}

/// A kind of file erasure recognises and never replaces by another kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Recognised {
    Checkpoint,
    Part,
    Scenario,
}

impl Recognised {
    fn description(self) -> &'static str {
        match self {
            Recognised::Checkpoint => {
                "an erasure checkpoint (`kind` = \"erasure run checkpoint\" or \"erasure orbits \
                 checkpoint\"; continue it with `erasure resume`)"
            }
            Recognised::Part => {
                "a job-array part (`kind` = \"erasure run part\"; `erasure merge` reads it)"
            }
            Recognised::Scenario => "a scenario file (*.toml)",
        }
    }
}

/// The erasure kind of the existing file at `path`, from its name (`*.toml`) or its HDF5 root
/// attribute `kind`.
fn recognise(path: &Path) -> Option<Recognised> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
    {
        return Some(Recognised::Scenario);
    }
    if !h5file::starts_as_hdf5(path) {
        return None;
    }
    let file = h5file::open_to_read(path).ok()?;
    match h5file::read_text_attr(&file, "kind").ok()?.as_str() {
        CHECKPOINT_KIND | ORBIT_CHECKPOINT_KIND => Some(Recognised::Checkpoint),
        PART_KIND => Some(Recognised::Part),
        _ => None,
    }
}

/// Why the existing regular file at `path` may not be replaced by an output of `kind`, in
/// words (None: it may). The scenario file this command read is refused before this, by
/// `output::h5file` (it names that file).
pub fn refusal(path: &Path, kind: OutputKind) -> Option<String> {
    let found = recognise(path);
    let same = matches!(
        (found, kind),
        (Some(Recognised::Checkpoint), OutputKind::Checkpoint)
            | (Some(Recognised::Part), OutputKind::Part)
    );
    if let Some(found) = found
        && !same
    {
        return Some(format!(
            "it is {}; erasure never replaces such a file by another kind of output, even with \
             --force (choose another name, or remove it yourself)",
            found.description()
        ));
    }
    // a checkpointed run's own saves (module docs)
    if same && kind == OutputKind::Checkpoint {
        return None;
    }
    (!FORCE.load(Ordering::SeqCst)).then(|| {
        "the file exists; erasure replaces an existing file only when asked: pass --force to \
         replace it, or choose another name"
            .to_string()
    })
}

/// Was the command given `--force`?
pub fn replacing_allowed() -> bool {
    FORCE.load(Ordering::SeqCst)
}
