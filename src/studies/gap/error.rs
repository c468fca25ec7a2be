//! What can stop a gap diagnosis or self-test: a file, a run, the lab record, or a plan the
//! self-test cannot honour. Every variant says where.

use crate::io::error::{FileError, PlotError};
use crate::io::lab::CsvError;
use crate::lab_test::job::JobError;
use crate::scene::SceneError;

#[derive(Debug, thiserror::Error)]
pub enum GapError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// One programme run of the study failed.
    #[error("run {name}: {source}")]
    Run { name: String, source: Box<GapError> },
    #[error(transparent)]
    Job(#[from] JobError),
    /// The lab record (or a scene) did not parse or validate.
    #[error(transparent)]
    Record(#[from] SceneError),
    /// A curve or crack-map CSV the record names is malformed.
    #[error(transparent)]
    Csv(#[from] CsvError),
    #[error("cannot start {threads} threads: {source}")]
    Threads {
        threads: usize,
        source: rayon::ThreadPoolBuildError,
    },
    /// A stage on the cluster failed, or was left running (`ClusterError::Pending`).
    #[error(transparent)]
    Cluster(#[from] crate::studies::cluster::ClusterError),
    /// The self-test was asked for what it cannot do.
    #[error("{0}")]
    Plan(String),
}

impl From<std::fmt::Error> for GapError {
    fn from(e: std::fmt::Error) -> Self {
        GapError::File(e.into())
    }
}
