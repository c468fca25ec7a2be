//! The GPU pictures of a run — failure.png and the frame sequence — behind one seam, so that
//! `run` reads the same with and without the `render` feature. Built without it, a run that
//! asks for pictures writes every result and ends with exit status 3 saying why there are none
//! (as on a machine without a driver); `--no-render` asks for none.

use anyhow::Result;
use rockdem::app::render::Style;
use rockdem::lab_test::snapshot::Snapshot;
use std::path::Path;

/// The words of the refusal in a build without the renderer.
#[cfg(not(feature = "render"))]
pub const NO_RENDER: &str =
    "this rockdem was built without the `render` feature: no pictures (build with the default features)";

#[cfg(feature = "render")]
pub use rockdem::app::render::frames::FrameWriter;

/// A build without the renderer has no frame writer: the type has no value.
#[cfg(not(feature = "render"))]
pub enum FrameWriter {}

#[cfg(not(feature = "render"))]
impl FrameWriter {
    pub fn send(&mut self, _snapshot: Snapshot) {
        match *self {}
    }
}

/// The renderer of one run and the first reason a picture could not be drawn.
pub struct RunPictures {
    #[cfg(feature = "render")]
    renderer: Option<rockdem::app::render::Offscreen>,
    #[cfg(feature = "render")]
    style: Option<Style>,
    error: Option<String>,
}

impl RunPictures {
    /// Opens the renderer when `style` asks for pictures.
    pub fn open(style: Option<Style>) -> Self {
        #[cfg(feature = "render")]
        {
            let (renderer, error) = match style.as_ref().map(|_| super::open_renderer()) {
                Some(Ok(r)) => (Some(r), None),
                Some(Err(e)) => (None, Some(e)),
                None => (None, None),
            };
            Self {
                renderer,
                style,
                error,
            }
        }
        #[cfg(not(feature = "render"))]
        {
            let error = style.as_ref().map(|_| NO_RENDER.to_string());
            Self { error }
        }
    }

    /// A frame writer into `dir` every `every` test steps from `from_step`, when pictures are
    /// drawn; it takes the renderer until `frames_done` hands it back.
    #[cfg_attr(not(feature = "render"), allow(unused_variables))]
    pub fn start_frames(
        &mut self,
        dir: &Path,
        every: u64,
        from_step: u64,
    ) -> Result<Option<FrameWriter>> {
        #[cfg(feature = "render")]
        if let (Some(style), Some(r)) = (&self.style, self.renderer.take()) {
            return Ok(Some(FrameWriter::start(
                r,
                dir,
                style.clone(),
                every,
                from_step,
            )?));
        }
        Ok(None)
    }

    /// Ends the frame writer, says what it drew, and takes the renderer back.
    pub fn frames_done(&mut self, writer: FrameWriter, dir: &Path) {
        #[cfg(feature = "render")]
        match writer.finish() {
            Ok((stats, r)) => {
                if stats.frames > 0 {
                    eprintln!(
                        "{} frames in {}: {:.0} ms each to draw, {:.0} ms to write",
                        stats.frames,
                        dir.display(),
                        1e3 * stats.render_s / stats.frames as f64,
                        1e3 * stats.write_s / stats.frames as f64
                    );
                }
                self.renderer = Some(r);
            }
            Err(e) => self.error = Some(format!("frames: {e:#}")),
        }
        #[cfg(not(feature = "render"))]
        {
            let _ = dir;
            match writer {}
        }
    }

    /// Draws the end state to `path` with the style's title, or `title` when it has none.
    #[cfg_attr(not(feature = "render"), allow(unused_variables))]
    pub fn failure(&mut self, snapshot: &Snapshot, title: String, path: &Path) {
        #[cfg(feature = "render")]
        if let (Some(r), Some(style)) = (self.renderer.as_mut(), &self.style) {
            let style = Style {
                title: Some(style.title.clone().unwrap_or(title)),
                ..style.clone()
            };
            if let Err(e) = rockdem::app::render::files::write_picture(r, snapshot, &style, path) {
                self.error = Some(format!("failure.png: {e:#}"));
            }
        }
    }

    /// The first reason a picture is missing, if any.
    pub fn error(self) -> Option<String> {
        self.error
    }
}
