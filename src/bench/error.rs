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
    /// The segmenter failed on a view.
    #[error(transparent)]
    Segment(#[from] crate::segment::SegmentError),
    /// The worker threads cannot start.
    #[error("cannot start {jobs} worker threads: {reason}")]
    Threads {
        /// Threads asked for.
        jobs: usize,
        /// What rayon said.
        reason: String,
    },
}

/// A pool of `jobs` worker threads (at least one) for a benchmark's views or trials.
///
/// # Errors
/// [`BenchError::Threads`] when the threads cannot start.
pub fn pool(jobs: usize) -> Result<rayon::ThreadPool, BenchError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| BenchError::Threads {
            jobs,
            reason: e.to_string(),
        })
}
