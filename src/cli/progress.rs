//! The progress display of one run: genesis stages and test progress on stderr, and what the
//! run is asked to do as it goes (save checkpoints, stop on Ctrl-C, feed the frame writer).

use super::pictures::FrameWriter;
use indicatif::{ProgressBar, ProgressStyle};
use rockdem::lab_test::job::{self, JobObserver};
use rockdem::lab_test::loading::{Control, Progress};
use rockdem::lab_test::specimen::GenesisStage;
use rockdem::scene::MPA;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A spinner on stderr showing genesis stages and test progress; saves checkpoints when due,
/// stops the test when interrupted and hands snapshots to the frame writer.
pub struct RunMonitor {
    bar: Option<ProgressBar>,
    label: String,
    pub checkpoint: Option<(PathBuf, Duration)>,
    last_save: Instant,
    pub interrupt: Option<Arc<AtomicBool>>,
    pub frames: Option<(FrameWriter, u64)>,
}

impl RunMonitor {
    pub fn new(quiet: bool, label: &str) -> Self {
        let bar = (!quiet).then(|| {
            let b = ProgressBar::new_spinner();
            b.set_style(
                ProgressStyle::with_template("{spinner} {prefix} [{elapsed_precise}] {msg}")
                    .expect("valid template"),
            );
            b.set_prefix(label.to_string());
            b.enable_steady_tick(Duration::from_millis(200));
            b
        });
        Self {
            bar,
            label: label.to_string(),
            checkpoint: None,
            last_save: Instant::now(),
            interrupt: None,
            frames: None,
        }
    }
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl JobObserver for RunMonitor {
    fn genesis(&mut self, stage: GenesisStage) {
        if let Some(b) = &self.bar {
            b.set_message(match stage {
                GenesisStage::Expanding { stage, of } => format!("genesis: expanding {stage}/{of}"),
                GenesisStage::Servo { step } => {
                    format!("genesis: installing isotropic stress (step {step})")
                }
                GenesisStage::Settling => "genesis: bonding and settling".into(),
            });
        }
    }
    fn test(&mut self, p: Progress) -> Control {
        if let Some(b) = &self.bar {
            let r = p.row;
            b.set_message(format!(
                "{}: step {} strain {:.3} % stress {:.1} MPa (peak {:.1}) cracks {} tensile / {} shear",
                self.label,
                r.step,
                100.0 * r.strain_axial,
                r.stress / MPA,
                p.peak_stress / MPA,
                r.cracks_tensile,
                r.cracks_shear
            ));
        }
        match &self.interrupt {
            Some(flag) if flag.load(Ordering::Relaxed) => Control::Stop,
            _ => Control::Continue,
        }
    }
    fn checkpoint_due(&mut self) -> bool {
        matches!(&self.checkpoint, Some((_, every)) if self.last_save.elapsed() >= *every)
    }
    fn save(&mut self, checkpoint: &job::Checkpoint) {
        let Some((path, _)) = &self.checkpoint else {
            return;
        };
        self.last_save = Instant::now();
        if let Err(e) = rockdem::io::checkpoint::save(path, checkpoint) {
            eprintln!("warning: checkpoint not saved: {e:#}");
        }
    }
    fn snapshot_interval(&self) -> Option<u64> {
        self.frames.as_ref().map(|(_, n)| *n)
    }
    fn snapshot(&mut self, snapshot: rockdem::lab_test::snapshot::Snapshot) {
        if let Some((writer, _)) = &mut self.frames {
            // A stopped render thread reports its error when the run ends.
            writer.send(snapshot);
        }
    }
}
