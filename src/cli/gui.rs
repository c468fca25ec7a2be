//! `rockdem gui`: the desktop window.

use super::*;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct GuiCommand {
    /// The scene to load (default: the built-in Heishan defaults). The picker lists
    /// scenes/*.ron under the working directory.
    pub scene: Option<PathBuf>,
    /// Start playing as soon as the specimen is built.
    #[arg(long)]
    pub play: bool,
    /// Open the fracture inspector at start.
    #[arg(long)]
    pub inspector: bool,
    /// Save a screenshot of the window here after --after-steps test steps (or at the end of
    /// the test), then close. Implies --play.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    #[arg(long, default_value_t = 20_000)]
    pub after_steps: u64,
    /// Play for this many seconds, print frames per second and the solver's speed, and
    /// close (the GUI benchmark).
    #[arg(long)]
    pub bench_s: Option<f64>,
    /// Redraws per second at most (default 60; 4 on a software rasteriser such as llvmpipe,
    /// which draws on the solver's cores). Input always redraws at once.
    #[arg(long)]
    pub max_fps: Option<f64>,
}

impl GuiCommand {
    pub fn run(&self) -> Result<()> {
        // The same errors as `run` for a bad scene, before a window opens.
        if let Some(scene) = &self.scene {
            load_scene(scene)?;
        }
        #[cfg(feature = "gui")]
        return rockdem::app::gui::run(rockdem::app::gui::GuiOptions {
            scene: self.scene.clone(),
            play: self.play || self.screenshot.is_some(),
            screenshot: self.screenshot.clone(),
            screenshot_after_steps: self.after_steps,
            inspector: self.inspector,
            bench_s: self.bench_s,
            max_fps: self.max_fps,
        })
        .map_err(Into::into);
        #[cfg(not(feature = "gui"))]
        anyhow::bail!(
            "this rockdem was built without the `gui` feature (build with the default features)"
        )
    }
}
