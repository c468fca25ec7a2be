//! Checkpoint files: a running test saved so that `rockdem run --resume` continues it bit for
//! bit. The file is the postcard encoding of `job::Checkpoint`, written to a temporary name and
//! renamed, so a kill while saving leaves the previous checkpoint whole.

use crate::lab_test::job::Checkpoint;
use crate::scene::Scene;
use std::path::{Path, PathBuf};

/// A checkpoint that could not be saved or used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot encode the checkpoint: {0}")]
    Encode(postcard::Error),
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not a checkpoint of this version: {source}")]
    Foreign {
        path: PathBuf,
        source: postcard::Error,
    },
    #[error("{path} was saved for a different scene or seed; run without --resume to start over")]
    OtherScene { path: PathBuf },
}

/// Saves `checkpoint` at `path` (creating its folder), atomically.
pub fn save(path: &Path, checkpoint: &Checkpoint) -> Result<(), CheckpointError> {
    let write = |p: &Path, source| CheckpointError::Write {
        path: p.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| write(dir, e))?;
    }
    let bytes = postcard::to_allocvec(checkpoint).map_err(CheckpointError::Encode)?;
    let tmp = path.with_extension("bin.tmp");
    std::fs::write(&tmp, bytes).map_err(|e| write(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| write(path, e))
}

/// Loads the checkpoint at `path`, refusing one saved for another scene or seed.
pub fn load(path: &Path, scene: &Scene) -> Result<Checkpoint, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let cp: Checkpoint =
        postcard::from_bytes(&bytes).map_err(|source| CheckpointError::Foreign {
            path: path.to_path_buf(),
            source,
        })?;
    if &cp.scene != scene {
        return Err(CheckpointError::OtherScene {
            path: path.to_path_buf(),
        });
    }
    Ok(cp)
}
