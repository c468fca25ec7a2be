//! What can stop a study on the cluster, and what it leaves running.

use crate::io::error::FileError;
use std::path::PathBuf;

/// Units left running on the cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct Submitted {
    pub stage: String,
    /// Units queued or running.
    pub units: usize,
    /// Their array jobs.
    pub jobs: Vec<u64>,
    /// The job that runs `rockdem collect` after them (None when one was already chained).
    pub collect: Option<u64>,
}

impl std::fmt::Display for Submitted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ids: Vec<String> = self.jobs.iter().map(|j| j.to_string()).collect();
        write!(
            f,
            "stage {}: {} units queued or running on Slurm (job {})",
            self.stage,
            self.units,
            ids.join(", ")
        )?;
        match self.collect {
            Some(c) => write!(f, "; job {c} collects them when they finish"),
            None => write!(f, "; a collect job is already waiting for them"),
        }
    }
}

/// A unit that did not complete on the cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedUnit {
    pub name: String,
    pub index: usize,
    /// `JOB_TASK`.
    pub task: String,
    /// Slurm's word for it (FAILED, CANCELLED, TIMEOUT, …) and exit code, where still known.
    pub state: String,
    pub err_file: PathBuf,
    /// The last line of its error file.
    pub last_error: String,
}

#[derive(Debug, thiserror::Error)]
pub enum ClusterError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{tool} {what}: {message}")]
    Tool {
        tool: &'static str,
        what: String,
        message: String,
    },
    #[error("--executor slurm: {path}: {why}")]
    Path { path: PathBuf, why: String },
    #[error("{} of the stage's units did not complete on Slurm:\n{}\nre-run the same command (or `rockdem collect DIR`) to submit them again", failed.len(), describe(failed))]
    Incomplete { failed: Vec<FailedUnit> },
    #[error("task {task} left the queue but its output file {} is not here: the study folder {} must be on a file system that every node shares (and the binary {} too)", out_file.display(), dir.display(), binary.display())]
    NotShared {
        task: String,
        out_file: PathBuf,
        dir: PathBuf,
        binary: PathBuf,
    },
    /// Not a failure: the stage runs on, and its collect job carries the study on.
    #[error("{0}")]
    Pending(Submitted),
}

fn describe(failed: &[FailedUnit]) -> String {
    failed
        .iter()
        .map(|f| format!("  {f}"))
        .collect::<Vec<_>>()
        .join("\n")
}

impl std::fmt::Display for FailedUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "unit {} (index {}), task {}: {}; {}: {}",
            self.name,
            self.index,
            self.task,
            self.state,
            self.err_file.display(),
            if self.last_error.is_empty() {
                "(empty)"
            } else {
                &self.last_error
            }
        )
    }
}
