//! Drives: long computations that save as they go, above `output` (they compute through
//! `report` and `montecarlo` and save through `output`). A drive is called the same way by the
//! command line and by any other front end: it takes an [`Observer`] for its messages, its
//! progress and the request to stop, and returns a typed outcome; it never prints, never reads
//! a flag and never ends the process. Signal handling, progress bars, printing and exit codes
//! are the caller's.

pub mod checkpointed;
pub mod orbits;
pub mod part;

/// What a drive tells its caller as it runs, and how the caller asks it to stop.
pub trait Observer: Sync {
    /// A one-line message for the user (what is held in memory, each save, where it resumed).
    fn notice(&self, text: &str);
    /// The work starts: `total` units, `done` of them already done (a resumed run).
    fn begin(&self, total: u64, done: u64);
    /// `units` more units are done (called from the worker threads).
    fn advance(&self, units: u64);
    /// Asked before each unit of work (each star): true stops the drive at the next safe point,
    /// where it saves its state and returns how far it got.
    fn stop_requested(&self) -> bool;
}

/// Why a drive did not start, stopped with an error or could not finish.
#[derive(Debug, thiserror::Error)]
pub enum DriveError {
    /// A refused request or file, in words naming the flag or file and what is allowed.
    #[error("{0}")]
    Refused(String),
    /// What failed, in the run's words, and the underlying error.
    #[error("{context}")]
    Context {
        context: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error(transparent)]
    Lock(#[from] crate::output::lock::LockError),
    #[error(transparent)]
    Checkpoint(#[from] crate::output::checkpoint::CheckpointError),
    #[error(transparent)]
    Output(#[from] crate::output::h5file::Hdf5WriteError),
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
    /// The OS refused the worker threads: what failed and what to try, for an error that
    /// otherwise says only "Resource temporarily unavailable".
    #[error(
        "cannot start {threads} worker thread(s): the operating system refused ({reason}); each \
         thread needs memory and address space for its stack, so a memory limit (ulimit -v, a \
         cgroup) or a process limit (ulimit -u) can be in the way: try fewer threads \
         (--threads 1) or fewer stars, or raise the limit"
    )]
    Threads { threads: usize, reason: String },
}

impl DriveError {
    pub(crate) fn context(
        context: String,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Self::Context {
            context,
            source: Box::new(source),
        }
    }
}
