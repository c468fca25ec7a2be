//! `rockdem check`: a scene parsed and validated, nothing run.

use super::*;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CheckCommand {
    /// The scene file (RON).
    pub scene: PathBuf,
}

impl CheckCommand {
    pub fn run(&self) -> Result<()> {
        let s = load_scene(&self.scene)?;
        println!("{}: valid scene `{}`", self.scene.display(), s.name);
        Ok(())
    }
}
