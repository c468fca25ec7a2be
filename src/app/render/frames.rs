//! Frame sequences: a render thread fed with snapshots while the solver runs.
//!
//! The solver hands each snapshot to a bounded queue and goes on; the render thread draws it
//! offscreen and writes `frame_NNNNNN.png`, numbered by test step / interval, so a resumed run
//! continues the same sequence. Only when the queue is full (the renderer has fallen several
//! frames behind) does the solver wait: every requested frame is written, none dropped.
//! `frames.csv` lists each frame's step, strain, stress and crack counts.

use super::{Camera, Offscreen, Style};
use crate::app::render::RenderError;
use crate::io::error::FileError;
use crate::lab_test::snapshot::Snapshot;

/// A picture or frame sequence that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    File(#[from] FileError),
    #[error("cannot encode {}: {message}", path.display())]
    Encode { path: PathBuf, message: String },
    #[error("cannot start the render thread: {0}")]
    Thread(std::io::Error),
    #[error("the render thread panicked")]
    Panicked,
}

type Result<T, E = PictureError> = std::result::Result<T, E>;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;
use std::time::Instant;

/// What a frame writer did.
#[derive(Debug, Clone, Default)]
pub struct FrameStats {
    pub frames: usize,
    /// Total time spent drawing and reading back, and encoding and writing PNGs, s.
    pub render_s: f64,
    pub write_s: f64,
    pub adapter: String,
}

pub struct FrameWriter {
    tx: Option<SyncSender<Snapshot>>,
    handle: Option<JoinHandle<Result<(FrameStats, Offscreen)>>>,
    /// Snapshots handed over.
    pub sent: usize,
}

/// Snapshots that may wait for the render thread before the solver is held up.
pub const QUEUE: usize = 4;

/// The file name of frame `index`.
pub fn frame_name(index: u64) -> String {
    format!("frame_{index:06}.png")
}

impl FrameWriter {
    /// Starts a render thread writing into `dir` with `renderer`. Frame k shows test step
    /// k·`interval`. A run resumed at test step `from_step` keeps the frames listed before it.
    pub fn start(
        mut renderer: Offscreen,
        dir: &Path,
        style: Style,
        interval: u64,
        from_step: u64,
    ) -> Result<FrameWriter> {
        std::fs::create_dir_all(dir).map_err(FileError::io("create", dir))?;
        keep_frames_before(&dir.join("frames.csv"), from_step)?;
        let dir: PathBuf = dir.to_path_buf();
        let (tx, rx) = sync_channel::<Snapshot>(QUEUE);
        let handle = std::thread::Builder::new()
            .name("render".into())
            .spawn(move || -> Result<(FrameStats, Offscreen)> {
                let mut stats = FrameStats {
                    adapter: renderer.ctx.describe(),
                    ..Default::default()
                };
                let index_path = dir.join("frames.csv");
                let resumed = index_path.exists();
                let file = std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(&index_path)
                    .map_err(FileError::io("write", &index_path))?;
                let mut index = csv::WriterBuilder::new()
                    .has_headers(false)
                    .from_writer(file);
                if !resumed {
                    index
                        .write_record([
                            "frame",
                            "step",
                            "strain_axial",
                            "stress_axial_mpa",
                            "cracks_tensile",
                            "cracks_shear",
                            "cracks_joint_tensile",
                            "cracks_joint_shear",
                        ])
                        .map_err(FileError::csv("write", &index_path))?;
                }
                let mut camera: Option<Camera> = None;
                for snap in rx {
                    let t = Instant::now();
                    // One camera for the whole sequence: the specimen box at the start.
                    let cam = *camera.get_or_insert_with(|| Camera::for_snapshot(&snap, &style));
                    let picture = renderer.picture(&snap, &style, &cam)?;
                    stats.render_s += t.elapsed().as_secs_f64();
                    let t = Instant::now();
                    let frame = snap.step / interval.max(1);
                    let path = dir.join(frame_name(frame));
                    write_png(&path, &picture)?;
                    let n = snap.crack_counts();
                    index
                        .write_record([
                            frame.to_string(),
                            snap.step.to_string(),
                            format!("{:.6e}", snap.strain_axial),
                            format!("{:.4}", snap.stress_axial / 1e6),
                            n[0].to_string(),
                            n[1].to_string(),
                            n[2].to_string(),
                            n[3].to_string(),
                        ])
                        .map_err(FileError::csv("write", &index_path))?;
                    stats.write_s += t.elapsed().as_secs_f64();
                    stats.frames += 1;
                }
                index.flush().map_err(FileError::io("write", &index_path))?;
                Ok((stats, renderer))
            })
            .map_err(PictureError::Thread)?;
        Ok(FrameWriter {
            tx: Some(tx),
            handle: Some(handle),
            sent: 0,
        })
    }

    /// Hands a snapshot over; waits only while the queue is full. False if the render thread has
    /// stopped (its error comes from `finish`).
    pub fn send(&mut self, snap: Snapshot) -> bool {
        let Some(tx) = &self.tx else {
            return false;
        };
        if tx.send(snap).is_ok() {
            self.sent += 1;
            true
        } else {
            self.tx = None;
            false
        }
    }

    /// Waits for the queue to drain and the thread to end; hands the renderer back.
    pub fn finish(mut self) -> Result<(FrameStats, Offscreen)> {
        self.tx = None;
        let handle = self.handle.take().expect("finished once");
        handle.join().map_err(|_| PictureError::Panicked)?
    }
}

/// Drops the rows of `frames.csv` at or after `step` (frames a resumed run draws again).
fn keep_frames_before(index: &Path, step: u64) -> Result<()> {
    if !index.exists() {
        return Ok(());
    }
    if step == 0 {
        return Ok(std::fs::remove_file(index).map_err(FileError::io("remove", index))?);
    }
    let text = std::fs::read_to_string(index).map_err(FileError::io("read", index))?;
    let mut kept = String::new();
    for (k, line) in text.lines().enumerate() {
        let row_step = line.split(',').nth(1).and_then(|v| v.parse::<u64>().ok());
        if k == 0 || row_step.is_some_and(|s| s < step) {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    Ok(std::fs::write(index, kept).map_err(FileError::io("write", index))?)
}

/// Writes a picture as an RGB PNG through a temporary file, so a killed run never leaves a
/// truncated picture under the final name. Fast compression: frames are many and large.
pub fn write_png(path: &Path, picture: &image::RgbaImage) -> Result<()> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    let rgb = image::DynamicImage::ImageRgba8(picture.clone()).into_rgb8();
    let tmp = path.with_extension("png.tmp");
    {
        let file = std::fs::File::create(&tmp).map_err(FileError::io("write", &tmp))?;
        let w = std::io::BufWriter::new(file);
        PngEncoder::new_with_quality(w, CompressionType::Fast, FilterType::Adaptive)
            .write_image(
                rgb.as_raw(),
                rgb.width(),
                rgb.height(),
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| PictureError::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
    }
    std::fs::rename(&tmp, path).map_err(FileError::io("write", path))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_resumed_run_keeps_the_frames_listed_before_its_step() {
        let dir = std::env::temp_dir().join(format!("rockdem-frames-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let index = dir.join("frames.csv");
        std::fs::write(&index, "frame,step,x\n0,0,a\n1,500,b\n2,1000,c\n3,1500,d\n").unwrap();
        super::keep_frames_before(&index, 1000).unwrap();
        assert_eq!(
            std::fs::read_to_string(&index).unwrap(),
            "frame,step,x\n0,0,a\n1,500,b\n"
        );
        super::keep_frames_before(&index, 0).unwrap();
        assert!(!index.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
