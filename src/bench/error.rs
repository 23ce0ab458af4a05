//! Why a benchmark could not run (a failed trial is a record, not an error).

use std::path::PathBuf;

use crate::collision::MatrixError;

/// A benchmark that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The targets file cannot be read.
    #[error("cannot read `{}`: {reason}", path.display())]
    ReadTargets {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        reason: String,
    },
    /// The targets file is not what a targets file holds.
    #[error("`{}`: {reason}", path.display())]
    BadTargets {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The robot's self-collision matrix cannot be read.
    #[error(transparent)]
    Robot(#[from] MatrixError),
    /// The worker threads cannot start.
    #[error("cannot start {jobs} worker threads: {reason}")]
    Threads {
        /// Threads asked for.
        jobs: usize,
        /// What rayon said.
        reason: String,
    },
}
