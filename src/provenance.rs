//! What produced an output: crate version and git commit (recorded at build time).

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit the binary was built from ("unknown" outside a git checkout), with
/// "-dirty" appended when the work tree had uncommitted changes.
pub const GIT_COMMIT: &str = env!("ERASURE_GIT_COMMIT");
