//! The `rockdem` command line: thin, over the library.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use rockdem::app::render::files::{render_runs, write_picture, LabelledRun, Sheet, FAILURE_FILE};
use rockdem::app::render::frames::FrameWriter;
use rockdem::app::render::{ColorMap, Layers, Offscreen, Style};
use rockdem::io::output::{self, Staging};
use rockdem::lab_test::job::{self, JobError, JobObserver};
use rockdem::lab_test::loading::{Control, Progress};
use rockdem::lab_test::snapshot::Field;
use rockdem::lab_test::specimen::GenesisStage;
use rockdem::scene::{Scene, SceneError, MPA};
use rockdem::studies::calibrate::{calibrate, Targets};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Parser)]
#[command(
    name = "rockdem",
    version,
    about = "2D bonded-particle DEM of rock (PFC2D-style contact bonds): build a specimen, load it, read UCS, E, ν, CIS, CDS and AE.",
    long_about = "rockdem builds a bonded disk specimen from a scene file (RON, see scenes/heishan_ucs.ron \
for every field with its unit and default), loads it in a laboratory test and writes what a rock \
mechanic reads off it.\n\nExamples:\n  rockdem run scenes/heishan_ucs.ron --out results/heishan\n  \
rockdem calibrate scenes/heishan_ucs.ron --target ucs_mpa=132.3,young_gpa=12.0 --out results/cal\n  \
rockdem sweep scenes/ks_sweep.ron --out results/ks\n  \
rockdem run scenes/layered_45.ron --out results/l45 --frames 500\n  \
rockdem render results/l45 --color-by displacement --out l45.png\n  \
rockdem dfn scenes/heishan_dfn.ron --out results/dfn\n  \
rockdem bench --particles 20000\n\nA run interrupted with Ctrl-C saves its test and continues with --resume.\n\nExit status: 0 done, 1 failed, 2 bad input (scene, file, value), 3 results written but pictures missing (no GPU/software driver), 130 interrupted."
)]
struct Cli {
    /// Worker threads (default: all cores; also RAYON_NUM_THREADS). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// No progress display on stderr.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the scene's test and write summary.json, curve.csv, cracks.csv, ae.csv, curve.png,
    /// cracks.png, final.snap and failure.png (the specimen at the end, rendered) into DIR — all
    /// of them, or none: a failed run leaves only DIR.partial. With --frames N, also
    /// DIR/frames/frame_NNNNNN.png every N steps and DIR/frames/frames.csv.
    Run {
        /// The scene file (RON).
        scene: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Override the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Save a checkpoint of the running test to DIR.partial/checkpoint.bin every this many
        /// seconds (0: never). Ctrl-C also saves one before stopping.
        #[arg(long, default_value_t = 30.0)]
        checkpoint_every_s: f64,
        /// Continue the test saved in DIR.partial/checkpoint.bin (same scene and seed) instead of
        /// starting over; the result is identical to an uninterrupted run.
        #[arg(long)]
        resume: bool,
        /// Write a rendered frame every N test steps into DIR/frames (e.g. 500 for a few hundred
        /// frames of the Heishan test). Rendering runs beside the solver, fed with snapshots.
        #[arg(long, value_name = "N")]
        frames: Option<u64>,
        /// Write no pictures from the GPU (failure.png, frames): for machines without a driver.
        #[arg(long)]
        no_render: bool,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Draw saved states again, with other layers, colours, size or zoom. PATH is a snapshot
    /// (final.snap), a run folder (draws its final.snap) or a sweep folder (draws every
    /// scenario at one camera and scale, and a contact sheet).
    Render {
        path: PathBuf,
        /// Output PNG (default: render.png in the run folder, or beside the snapshot; for a
        /// sweep, the sheet's name; each scenario gets render.png).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Scale stiffness and bond strengths until UCS and E match targets; writes the calibrated
    /// scene (calibrated.ron), a log of every iteration (calibration.csv) and the final run.
    Calibrate {
        scene: PathBuf,
        /// Targets, e.g. ucs_mpa=132.3,young_gpa=12.0.
        #[arg(long)]
        target: String,
        #[arg(long)]
        out: PathBuf,
        /// Relative tolerance on both targets.
        #[arg(long, default_value_t = 0.02)]
        tolerance: f64,
        #[arg(long, default_value_t = 8)]
        max_iterations: usize,
    },
    /// Run every variant of the scene's `sweep` (in parallel, `sweep.parallel` at a time) into
    /// DIR/NN_field=value/, skipping scenarios already complete there (a killed sweep resumes);
    /// then write DIR/sweep.csv, DIR/sweep.png (UCS, CIS, E against the swept value, with the
    /// paper's range), DIR/cracks_sheet.png (every crack map side by side), each scenario's
    /// failure.png at one camera and scale, and DIR/failure_sheet.png (those side by side).
    Sweep {
        scene: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// No GPU pictures (failure.png, failure_sheet.png).
        #[arg(long)]
        no_render: bool,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Generate the scene's discrete fracture network over its domain and check it: writes
    /// dfn.csv (every trace), dfn_summary.csv (per set: count, P10, P20, P21, dip, length and
    /// spacing statistics next to the requested ones), dfn.png (the network) and
    /// dfn_statistics.png (rose diagrams and length histograms per set).
    Dfn {
        scene: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
    /// The scale-effect / REV study of the scene's `rev` (seed paper Section 3.3): square
    /// specimens of each size cut from DFN realisations at each orientation, tested in UCS.
    /// Writes DIR/<run>/ per specimen (skipped when complete: a killed study resumes),
    /// DIR/rev.csv, DIR/rev.png (E, UCS, CIS against size, per orientation, mean ± sd, REV
    /// marked), DIR/rev.json (the REV by each property and by failure patterns, with the
    /// criteria), and per size DIR/failure_sheet_<size>m.png across orientations.
    Rev {
        scene: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// No GPU pictures (failure pictures and sheets).
        #[arg(long)]
        no_render: bool,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Time the solver on a bonded specimen under compression: particle-steps per second.
    Bench {
        /// Approximate particle count of the specimen (2:1 tall, Heishan material).
        #[arg(long, default_value_t = 20_000)]
        particles: usize,
        /// Timed steps (after genesis and a short start-up of loading).
        #[arg(long, default_value_t = 3000)]
        steps: u64,
        /// Add layered bonded smooth joints at this spacing (m) to time joint contacts too,
        /// e.g. 0.0005 makes a third of the contacts joint contacts.
        #[arg(long)]
        joint_spacing: Option<f64>,
        /// Time the renderer instead: frames of a synthetic bonded packing of --particles disks
        /// with 5 % of its bonds broken, at --size pixels, on the machine's adapter.
        #[arg(long)]
        render: bool,
        /// Picture size for --render, pixels on the long side.
        #[arg(long, default_value_t = 1024)]
        size: u32,
        /// Frames timed with --render.
        #[arg(long, default_value_t = 20)]
        frames: usize,
        /// Time the live run the GUI attaches to instead: play for this many seconds with a
        /// reader taking 4 snapshots a second (as the GUI on a software rasteriser), no drawing.
        #[arg(long, value_name = "S")]
        live_s: Option<f64>,
    },
    /// Open the desktop window: the scene's test runs live on a solver thread while the window
    /// draws the specimen (cracks by kind), the stress–strain, AE and crack curves, and the
    /// quasi-static checks; play, pause, step, reset, change the platen speed or damping, edit
    /// the main parameters, pan (drag), zoom (scroll), hover for data, export the view, and open
    /// the fracture inspector. Needs a display (or Xvfb) and a Vulkan/GL driver.
    Gui {
        /// The scene to load (default: the built-in Heishan defaults). The picker lists
        /// scenes/*.ron under the working directory.
        scene: Option<PathBuf>,
        /// Start playing as soon as the specimen is built.
        #[arg(long)]
        play: bool,
        /// Open the fracture inspector at start.
        #[arg(long)]
        inspector: bool,
        /// Save a screenshot of the window here after --after-steps test steps (or at the end of
        /// the test), then close. Implies --play.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        #[arg(long, default_value_t = 20_000)]
        after_steps: u64,
        /// Play for this many seconds, print frames per second and the solver's speed, and
        /// close (the GUI benchmark).
        #[arg(long)]
        bench_s: Option<f64>,
        /// Redraws per second at most (default 60; 4 on a software rasteriser such as llvmpipe,
        /// which draws on the solver's cores). Input always redraws at once.
        #[arg(long)]
        max_fps: Option<f64>,
    },
    /// Diagnose the sim-to-real gap: calibrate the scene on the lab record's UCS and E, run the
    /// laboratory programme the record has (UCS test; Brazilian test if it has a tensile
    /// strength; a confined test at its σ3/UCS) over several seeds, measure every held-out
    /// observable against the lab by loading stage and region, then add each effect of the
    /// library (microcracks, Weibull bonds, grain clusters, platen friction, loading rate,
    /// resolution, rolling resistance) at three strengths, re-calibrate, and rank them by how far they shrink the
    /// gap. Writes DIR/gap.md (verdict first), gap.json, residuals.png, ranking.png, curves.png;
    /// every run is cached in DIR/runs, so a killed diagnosis resumes.
    ///
    /// `rockdem gap selftest --out DIR` proves it on synthetic records made with a withheld
    /// effect (or none, or a change outside the library).
    #[command(args_conflicts_with_subcommands = true)]
    Gap {
        #[command(subcommand)]
        action: Option<GapAction>,
        /// The lab record (RON; see assets/lab/heishan.ron for every field).
        #[arg(long, required = false)]
        lab: Option<PathBuf>,
        /// The base scene (its test is replaced by the programme's).
        #[arg(long)]
        scene: Option<PathBuf>,
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        options: GapArgs,
    },
    /// Parse and validate a scene without running it.
    Check { scene: PathBuf },
}

#[derive(Subcommand)]
enum GapAction {
    /// Blind test of the diagnosis: synthetic lab records from the model with one effect
    /// switched on at a random strength (or none, or a change the library does not hold: a
    /// contact stiffness ratio kn/ks × 2–3, bond shear strengths × 0.45–0.65), a fresh seed and
    /// measurement noise, each diagnosed from its record alone. The residual threshold |z| is tuned on a separate set of cases (the false-alarm share is fixed at 5 %).
    /// Writes DIR/selftest.md (confusion matrix, top-1 accuracy, false positives, held-out
    /// shrink, how visible each library strength is), selftest.json and DIR/cases/NNN/ (each
    /// record and its hidden truth).
    Selftest {
        #[arg(long)]
        out: PathBuf,
        /// The reduced self-test (CI): ~450 particles, 2 seeds, 1 tuning + 2 scoring cases per
        /// class, 3 specimens a record. The full one: 1100 particles, 12 seeds, 2 + 3 per class
        /// (30 scoring cases), 5 specimens a record.
        #[arg(long)]
        quick: bool,
        /// Base scene (default: the built-in Heishan granite of Table 1).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Seed of the self-test (library packings, cases, noise): another seed is a fresh set
        /// of blind cases. Default: the scene's.
        #[arg(long)]
        seed: Option<u64>,
        /// Tuning cases per class (default 2; 1 with --quick). The library's runs in DIR/runs
        /// are reused by a self-test of the same seed with other counts.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        tuning: Option<u64>,
        /// Scored cases per class (default 3; 2 with --quick): 10 classes, so 2 gives the
        /// 20 blind cases the aim asks for at the least.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        scoring: Option<u64>,
        /// Specimens of each test (UCS, Brazilian, confined) per synthetic record, 2 to 16
        /// (default 5, the ISRM suggested methods' least; 3 with --quick). A record's noise falls
        /// as 1/√specimens, so this says how much lab data a diagnosis needs. Case k's first
        /// specimens are the same runs at any count: a larger count reuses the smaller's.
        #[arg(long, value_parser = clap::value_parser!(u64)
            .range(2..=rockdem::studies::gap::study::MAX_SPECIMENS as u64))]
        specimens: Option<u64>,
        #[command(flatten)]
        options: GapArgs,
    },
}

/// Settings of the gap diagnosis (defaults: `gap::study::GapOptions`).
#[derive(clap::Args, Clone, Debug)]
struct GapArgs {
    /// Seeds per configuration: the model's own spread, and how sharp each library point is
    /// (default 12; 2 with --quick; at least 2, since one seed has no spread).
    #[arg(long)]
    seeds: Option<usize>,
    /// Seeds of the base and of the resolution entries (default 12; 2 with --quick; at least
    /// --seeds). The base's mean is what every record is judged against, so its error is shared
    /// by every candidate; the other entries run the base's first --seeds packings and add
    /// their change from them to the base's mean.
    #[arg(long)]
    base_seeds: Option<usize>,
    /// Particles per UCS specimen, about (default 1100; the diagnosis runs ~330 programmes).
    #[arg(long)]
    particles: Option<usize>,
    /// Programmes run at the same time (default 2).
    #[arg(long)]
    parallel: Option<usize>,
}

impl GapArgs {
    fn options(&self, quick: bool) -> Result<rockdem::studies::gap::study::GapOptions, InputError> {
        let mut o = rockdem::studies::gap::study::GapOptions::default();
        if quick {
            o.seeds = 2;
            o.base_seeds = 2;
            o.particles = Some(450);
        }
        o.seeds = self.seeds.unwrap_or(o.seeds);
        if o.seeds < 2 {
            return Err(InputError::Seeds(o.seeds));
        }
        // Unset, it follows a larger --seeds (`LibrarySeeds::new`); set below it, it is refused.
        if let Some(b) = self.base_seeds {
            if b < o.seeds {
                return Err(InputError::BaseSeeds(b, o.seeds));
            }
            o.base_seeds = b;
        }
        o.particles = self.particles.or(o.particles);
        o.parallel = self.parallel.unwrap_or(o.parallel).max(1);
        Ok(o)
    }
}

/// How pictures are drawn (run, render).
#[derive(clap::Args, Clone, Debug)]
struct RenderArgs {
    /// Pixels on the long side of the specimen view (a legend strip is added below it).
    #[arg(long, default_value_t = 1024)]
    size: u32,
    /// Layers to draw, comma-separated: particles, bonds, cracks (all kinds) or tensile, shear,
    /// joint-tensile, joint-shear; joints; walls.
    #[arg(long, default_value = "particles,cracks,joints,walls", value_parser = parse_layers)]
    layers: Layers,
    /// Colour particles by a field: none, displacement, mean-stress, broken-bonds.
    #[arg(long, default_value = "none", value_parser = rockdem::app::render::parse_field)]
    color_by: Field,
    /// Colour map: viridis, magma, turbo, coolwarm, yellow-red, greys (default: coolwarm for
    /// mean stress, yellow-red for broken bonds, viridis otherwise).
    #[arg(long, value_parser = ColorMap::parse)]
    colormap: Option<ColorMap>,
    /// Colour range of the field, in the legend's unit (mm, MPa, count): LO,HI. Default: from
    /// the values (99.5th percentile).
    #[arg(long, value_parser = parse_pair, value_name = "LO,HI", allow_hyphen_values = true)]
    range: Option<(f64, f64)>,
    /// Show only this window of the specimen, m: X0,Y0,X1,Y1.
    #[arg(long, value_parser = parse_zoom, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    zoom: Option<[f64; 4]>,
    /// No legend strip (info line, crack kinds, scale bar, colour bar).
    #[arg(long)]
    no_legend: bool,
    /// No darker disk rims.
    #[arg(long)]
    no_outlines: bool,
    /// Title at the head of the legend (run pictures default to the scene and its result).
    #[arg(long)]
    title: Option<String>,
}

impl RenderArgs {
    fn style(&self) -> Style {
        Style {
            long_side_px: self.size.clamp(16, 8192),
            layers: self.layers,
            field: self.color_by,
            colormap: self
                .colormap
                .unwrap_or_else(|| ColorMap::for_field(self.color_by)),
            field_range: self
                .range
                .map(|(lo, hi)| (lo / self.color_by.scale(), hi / self.color_by.scale())),
            zoom: self.zoom,
            outlines: !self.no_outlines,
            legend: !self.no_legend,
            title: self.title.clone(),
        }
    }
}

fn parse_layers(s: &str) -> Result<Layers, String> {
    Layers::parse(s)
}

fn parse_numbers<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{s}`: {e}"))?;
    let a: [f64; N] = v
        .try_into()
        .map_err(|_| format!("`{s}`: expected {N} comma-separated numbers"))?;
    if a.iter().all(|x| x.is_finite()) {
        Ok(a)
    } else {
        Err(format!("`{s}`: numbers must be finite"))
    }
}

fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let [lo, hi] = parse_numbers::<2>(s)?;
    if hi > lo {
        Ok((lo, hi))
    } else {
        Err(format!("`{s}`: HI must be above LO"))
    }
}

fn parse_zoom(s: &str) -> Result<[f64; 4], String> {
    let z = parse_numbers::<4>(s)?;
    if z[2] != z[0] && z[3] != z[1] {
        Ok(z)
    } else {
        Err(format!("`{s}`: the window has no area"))
    }
}

/// Bad input: reported with exit status 2.
#[derive(Debug, thiserror::Error)]
enum InputError {
    #[error("cannot read scene file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Job(#[from] JobError),
    #[error("--target {0}: expected ucs_mpa=VALUE,young_gpa=VALUE")]
    Target(String),
    #[error("--resume: {0}")]
    Resume(String),
    #[error("{0}: the scene has no `sweep` to run")]
    NoSweep(String),
    #[error("{0}: the scene has no `dfn`")]
    NoDfn(String),
    #[error("{0}: the scene has no `rev` study to run")]
    NoRev(String),
    #[error("{0}")]
    Lab(String),
    #[error("--base-seeds {0} is below --seeds {1}: the paired entries run the base's first packings, so the base needs at least as many")]
    BaseSeeds(usize, usize),
    #[error("--seeds {0}: the diagnosis weighs every residual by the model's seed-to-seed spread, which takes at least 2 seeds")]
    Seeds(usize),
    #[error("gap needs --lab LAB.ron --scene SCENE.ron --out DIR (or: gap selftest --out DIR)")]
    GapArgs,
}

/// The results are written but a picture is not (no adapter, or drawing failed): exit status 3.
#[derive(Debug, thiserror::Error)]
#[error("{0}\nthe results are written; pictures (failure.png, frames) are missing — re-draw them with `rockdem render` once a driver is installed")]
struct PicturesMissing(String);

fn main() {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: cannot start {n} threads: {e}");
            std::process::exit(1);
        }
    }
    let result = match &cli.command {
        Command::Run {
            scene,
            out,
            seed,
            checkpoint_every_s,
            resume,
            frames,
            no_render,
            render,
        } => cmd_run(
            scene,
            out,
            RunOptions {
                seed: *seed,
                checkpoint_every_s: *checkpoint_every_s,
                resume: *resume,
                frames: *frames,
                style: (!*no_render).then(|| render.style()),
            },
            cli.quiet,
        ),
        Command::Render { path, out, render } => cmd_render(path, out.as_deref(), &render.style()),
        Command::Calibrate {
            scene,
            target,
            out,
            tolerance,
            max_iterations,
        } => cmd_calibrate(scene, target, out, *tolerance, *max_iterations, cli.quiet),
        Command::Bench {
            particles,
            steps,
            joint_spacing,
            render,
            size,
            frames,
            live_s,
        } => {
            if let Some(s) = live_s {
                cmd_bench_live(*particles, *s)
            } else if *render {
                cmd_bench_render(*particles, *size, *frames)
            } else {
                cmd_bench(*particles, *steps, *joint_spacing)
            }
        }
        Command::Sweep {
            scene,
            out,
            no_render,
            render,
        } => {
            let style = (!*no_render).then(|| render.style());
            cmd_sweep(scene, out, style.as_ref(), cli.quiet)
        }
        Command::Dfn { scene, out } => cmd_dfn(scene, out),
        Command::Rev {
            scene,
            out,
            no_render,
            render,
        } => {
            let style = (!*no_render).then(|| render.style());
            cmd_rev(scene, out, style.as_ref(), cli.quiet)
        }
        Command::Gui {
            scene,
            play,
            inspector,
            screenshot,
            after_steps,
            bench_s,
            max_fps,
        } => {
            // The same errors as `run` for a bad scene, before a window opens.
            match scene.as_deref().map(load_scene).transpose() {
                Err(e) => Err(e),
                Ok(_) => rockdem::app::gui::run(rockdem::app::gui::GuiOptions {
                    scene: scene.clone(),
                    play: *play || screenshot.is_some(),
                    screenshot: screenshot.clone(),
                    screenshot_after_steps: *after_steps,
                    inspector: *inspector,
                    bench_s: *bench_s,
                    max_fps: *max_fps,
                }),
            }
        }
        Command::Gap {
            action,
            lab,
            scene,
            out,
            options,
        } => match action {
            Some(GapAction::Selftest {
                out,
                quick,
                scene,
                seed,
                tuning,
                scoring,
                specimens,
                options,
            }) => {
                let mut plan = if *quick {
                    rockdem::studies::gap::study::SelftestPlan::quick()
                } else {
                    rockdem::studies::gap::study::SelftestPlan::full()
                };
                plan.tuning = tuning.map_or(plan.tuning, |n| n as usize);
                plan.scoring = scoring.map_or(plan.scoring, |n| n as usize);
                plan.specimens = specimens.map_or(plan.specimens, |n| n as usize);
                options.options(*quick).map_err(Into::into).and_then(|o| {
                    cmd_gap_selftest(scene.as_deref(), *seed, out, &o, plan, cli.quiet)
                })
            }
            None => match (lab, scene, out) {
                (Some(lab), Some(scene), Some(out)) => options
                    .options(false)
                    .map_err(Into::into)
                    .and_then(|o| cmd_gap(lab, scene, out, &o, cli.quiet)),
                _ => Err(InputError::GapArgs.into()),
            },
        },
        Command::Check { scene } => load_scene(scene).map(|s| {
            println!("{}: valid scene `{}`", scene.display(), s.name);
        }),
    };
    if let Err(e) = result {
        let code = match e.downcast_ref::<InputError>() {
            Some(InputError::Job(JobError::Interrupted { .. })) => 130,
            Some(_) => 2,
            None if e.downcast_ref::<PicturesMissing>().is_some() => 3,
            None => 1,
        };
        eprintln!("error: {e:#}");
        std::process::exit(code);
    }
}

fn load_scene(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|source| InputError::Read {
        path: path.display().to_string(),
        source,
    })?;
    Ok(Scene::from_ron_str(&text, &path.display().to_string()).map_err(InputError::from)?)
}

/// A spinner on stderr showing genesis stages and test progress; saves checkpoints when asked.
struct Bar {
    bar: Option<ProgressBar>,
    label: String,
    checkpoint: Option<(PathBuf, Duration)>,
    last_save: Instant,
    interrupt: Option<Arc<AtomicBool>>,
    frames: Option<(FrameWriter, u64)>,
}

impl Bar {
    fn new(quiet: bool, label: &str) -> Self {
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
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl JobObserver for Bar {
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
        if let Err(e) = save_checkpoint(path, checkpoint) {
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

fn save_checkpoint(path: &Path, checkpoint: &job::Checkpoint) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let bytes = postcard::to_allocvec(checkpoint)?;
    let tmp = path.with_extension("bin.tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

fn load_checkpoint(path: &Path, scene: &Scene) -> Result<job::Checkpoint, InputError> {
    let bytes = std::fs::read(path)
        .map_err(|e| InputError::Resume(format!("cannot read {}: {e}", path.display())))?;
    let cp: job::Checkpoint = postcard::from_bytes(&bytes).map_err(|e| {
        InputError::Resume(format!(
            "{} is not a checkpoint of this version: {e}",
            path.display()
        ))
    })?;
    if &cp.scene != scene {
        return Err(InputError::Resume(format!(
            "{} was saved for a different scene or seed; run without --resume to start over",
            path.display()
        )));
    }
    Ok(cp)
}

struct RunOptions {
    seed: Option<u64>,
    checkpoint_every_s: f64,
    resume: bool,
    frames: Option<u64>,
    /// How to draw failure.png and frames; `None`: no pictures.
    style: Option<Style>,
}

/// Opens the renderer for pictures, saying which adapter draws them; on failure says why and
/// that the run goes on without pictures.
fn open_renderer() -> Result<Offscreen, String> {
    match Offscreen::new() {
        Ok(r) => {
            eprintln!("rendering on {}", r.ctx.describe());
            Ok(r)
        }
        Err(e) => {
            eprintln!(
                "warning: {e}\n  the test still runs and writes its results, without pictures"
            );
            Err(e.to_string())
        }
    }
}

fn cmd_run(path: &Path, dir: &Path, opts: RunOptions, quiet: bool) -> Result<()> {
    let mut scene = load_scene(path)?;
    if let Some(s) = opts.seed {
        scene.seed = s;
    }
    let checkpoint_path = Staging::staging_dir(dir).join("checkpoint.bin");
    let start = if opts.resume {
        Some(load_checkpoint(&checkpoint_path, &scene)?)
    } else {
        None
    };
    // A fresh run clears what an older one left in DIR.partial; a resumed one keeps its frames.
    let staging = if opts.resume {
        Staging::reuse(dir)?
    } else {
        Staging::new(dir)?
    };
    let mut renderer = None;
    let mut render_error = None;
    if opts.style.is_some() {
        match open_renderer() {
            Ok(r) => renderer = Some(r),
            Err(e) => render_error = Some(e),
        }
    }
    let t0 = Instant::now();
    let mut bar = Bar::new(quiet, &scene.name);
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second Ctrl-C while the checkpoint is written ends the process the usual way.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::Relaxed) {
                std::process::exit(130);
            }
        });
    }
    bar.interrupt = Some(interrupt);
    bar.checkpoint = Some((
        checkpoint_path.clone(),
        if opts.checkpoint_every_s > 0.0 {
            Duration::from_secs_f64(opts.checkpoint_every_s)
        } else {
            Duration::MAX
        },
    ));
    if let (Some(n), Some(style)) = (opts.frames.filter(|&n| n > 0), &opts.style) {
        if let Some(r) = renderer.take() {
            let from_step = start.as_ref().map_or(0, |cp| cp.test.steps);
            let writer =
                FrameWriter::start(r, &staging.path("frames"), style.clone(), n, from_step)?;
            bar.frames = Some((writer, n));
        }
    }
    let result = job::run_from(&scene, start, &mut bar);
    bar.finish();
    if let Some((writer, _)) = bar.frames.take() {
        match writer.finish() {
            Ok((stats, r)) => {
                if stats.frames > 0 {
                    eprintln!(
                        "{} frames in {}: {:.0} ms each to draw, {:.0} ms to write",
                        stats.frames,
                        dir.join("frames").display(),
                        1e3 * stats.render_s / stats.frames as f64,
                        1e3 * stats.write_s / stats.frames as f64
                    );
                }
                renderer = Some(r);
            }
            Err(e) => render_error = Some(format!("frames: {e:#}")),
        }
    }
    if let Err(JobError::Interrupted { step }) = &result {
        eprintln!(
            "interrupted at test step {step}; the test is saved in {}. Continue it with:\n  rockdem run {} --out {} --resume",
            checkpoint_path.display(),
            path.display(),
            dir.display()
        );
    }
    let out = result.map_err(InputError::from)?;
    let wall_s = t0.elapsed().as_secs_f64();
    for w in &out.warnings {
        eprintln!("warning: {w}");
    }
    let written = output::write_run_into(staging, &scene, &out, wall_s)?;
    if let (Some(r), Some(style)) = (renderer.as_mut(), &opts.style) {
        let style = Style {
            title: Some(
                style
                    .title
                    .clone()
                    .unwrap_or_else(|| picture_title(&scene, &out)),
            ),
            ..style.clone()
        };
        if let Err(e) = write_picture(r, &out.snapshot, &style, &written.join(FAILURE_FILE)) {
            render_error = Some(format!("failure.png: {e:#}"));
        }
    }
    let r = &out.results;
    println!(
        "{}: {} {:.1} MPa, E {:.2} GPa, ν {:.3}, CIS {}, CDS {}, cracks {} tensile / {} shear, {} particles, {} steps in {:.1} s ({:.2e} particle-steps/s)\nresults in {}",
        scene.name,
        match scene.loading.test {
            rockdem::scene::TestKind::Ucs => "UCS",
            rockdem::scene::TestKind::Brazilian => "peak F/(D·t)",
            rockdem::scene::TestKind::Biaxial => "peak σ1",
        },
        r.ucs / MPA,
        r.young_tangent / 1e9,
        r.poisson,
        r.cis.map(|v| format!("{:.1} MPa", v / MPA)).unwrap_or("-".into()),
        r.cds.map(|v| format!("{:.1} MPa", v / MPA)).unwrap_or("-".into()),
        r.cracks_tensile,
        r.cracks_shear,
        out.specimen.model.particles.len(),
        out.record.steps,
        wall_s,
        out.particle_steps_per_s,
        written.display()
    );
    if scene.loading.test == rockdem::scene::TestKind::Brazilian {
        println!(
            "Brazilian tensile strength 2F/(πDt) = {:.2} MPa",
            output::brazilian_tensile_strength(out.results.ucs) / MPA
        );
    }
    match render_error {
        Some(e) => Err(PicturesMissing(e).into()),
        None => Ok(()),
    }
}

/// The title line of a run's failure picture: the scene and its headline result.
fn picture_title(scene: &Scene, out: &job::JobOutcome) -> String {
    let peak = out.results.ucs / MPA;
    match scene.loading.test {
        rockdem::scene::TestKind::Ucs => format!("{}: UCS {peak:.1} MPa", scene.name),
        rockdem::scene::TestKind::Brazilian => format!(
            "{}: σt {:.1} MPa",
            scene.name,
            output::brazilian_tensile_strength(out.results.ucs) / MPA
        ),
        rockdem::scene::TestKind::Biaxial => format!(
            "{}: σ3 {:.0} MPa, peak σ1 {peak:.1} MPa",
            scene.name, scene.loading.confining_stress_mpa
        ),
    }
}

fn cmd_render(path: &Path, out: Option<&Path>, style: &Style) -> Result<()> {
    let snapshot_file = if path.is_dir() {
        path.join(output::SNAPSHOT_FILE)
    } else {
        path.to_path_buf()
    };
    if snapshot_file.is_file() {
        let snap = output::load_snapshot(&snapshot_file)?;
        let target = match out {
            Some(p) => p.to_path_buf(),
            None => snapshot_file.with_file_name("render.png"),
        };
        let mut r = Offscreen::new().map_err(|e| anyhow::anyhow!("{e}"))?;
        eprintln!("rendering on {}", r.ctx.describe());
        write_picture(&mut r, &snap, style, &target)?;
        println!("{}", target.display());
        return Ok(());
    }
    if !path.is_dir() {
        anyhow::bail!("{}: no such snapshot or folder", path.display());
    }
    // A sweep (or any folder of runs): every subfolder with a saved snapshot.
    let mut runs: Vec<LabelledRun> = std::fs::read_dir(path)
        .with_context(|| format!("cannot read {}", path.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.join(output::SNAPSHOT_FILE).is_file())
        .map(|dir| LabelledRun {
            label: dir
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned(),
            dir,
        })
        .collect();
    if runs.is_empty() {
        anyhow::bail!(
            "{}: neither a snapshot, nor a run folder with {}, nor a folder of such runs",
            path.display(),
            output::SNAPSHOT_FILE
        );
    }
    runs.sort_by(|a, b| a.dir.cmp(&b.dir));
    let sheet = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| path.join("render_sheet.png"));
    let mut r = Offscreen::new().map_err(|e| anyhow::anyhow!("{e}"))?;
    eprintln!("rendering on {}", r.ctx.describe());
    let title = format!("{}: {}", path.display(), legend_words());
    render_runs(
        &mut r,
        &runs,
        style,
        "render.png",
        &Sheet {
            path: &sheet,
            title: &title,
            columns: sheet_columns(runs.len()),
            cell_px: 400,
        },
    )?;
    println!("{} runs drawn; sheet {}", runs.len(), sheet.display());
    Ok(())
}

/// The colour key of crack marks, for sheet titles.
fn legend_words() -> &'static str {
    "red/blue: matrix tensile/shear cracks; orange/green: joint tensile/shear"
}

fn sheet_columns(n: usize) -> usize {
    if n > 10 {
        n.div_ceil(2).min(10)
    } else {
        n.max(1)
    }
}

fn parse_targets(text: &str) -> Result<Targets, InputError> {
    let (mut ucs, mut young) = (None, None);
    for part in text.split(',') {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| InputError::Target(text.into()))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| InputError::Target(text.into()))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(InputError::Target(text.into()));
        }
        match k.trim() {
            "ucs_mpa" => ucs = Some(v * MPA),
            "young_gpa" => young = Some(v * 1e9),
            _ => return Err(InputError::Target(text.into())),
        }
    }
    match (ucs, young) {
        (Some(ucs), Some(young)) => Ok(Targets { ucs, young }),
        _ => Err(InputError::Target(text.into())),
    }
}

fn cmd_calibrate(
    path: &Path,
    target: &str,
    dir: &Path,
    tolerance: f64,
    max_iterations: usize,
    quiet: bool,
) -> Result<()> {
    let base = load_scene(path)?;
    let targets = parse_targets(target)?;
    let t0 = Instant::now();
    let mut last: Option<job::JobOutcome> = None;
    let mut measure = |s: &Scene| -> Result<(f64, f64), InputError> {
        let mut bar = Bar::new(quiet, "calibrating");
        let out = job::run(s, &mut bar)?;
        bar.finish();
        let v = (out.results.ucs, out.results.young_tangent);
        last = Some(out);
        Ok(v)
    };
    let mut log = |it: &rockdem::studies::calibrate::Iteration| {
        eprintln!(
            "iteration {}: stiffness ×{:.4}, strength ×{:.4} → UCS {:.2} MPa ({:+.2} %), E {:.3} GPa ({:+.2} %)",
            it.iteration,
            it.stiffness_factor,
            it.strength_factor,
            it.ucs_mpa,
            100.0 * it.ucs_error,
            it.young_gpa,
            100.0 * it.young_error
        );
    };
    let (mut calibrated, converged, history) = calibrate(
        &base,
        targets,
        tolerance,
        max_iterations,
        &mut measure,
        &mut log,
    )?;
    calibrated.name = format!("{} (calibrated)", base.name);
    let staging = Staging::new(dir)?;
    let mut w = csv::Writer::from_path(staging.path("calibration.csv"))?;
    for it in &history {
        w.serialize(it)?;
    }
    w.flush()?;
    let header = format!(
        "// Calibrated by `rockdem calibrate` to UCS {:.2} MPa and E {:.3} GPa within {:.1} % ({}),\n// from {}.\n",
        targets.ucs / MPA,
        targets.young / 1e9,
        100.0 * tolerance,
        if converged { "converged" } else { "NOT converged: best iteration kept" },
        path.display()
    );
    std::fs::write(
        staging.path("calibrated.ron"),
        header + &calibrated.to_ron_string(),
    )?;
    let written = staging.commit()?;
    // The final run's own outputs, beside the calibration. A converged calibration's last
    // iteration ran exactly the calibrated scene (the run is deterministic); otherwise the best
    // iteration is run again.
    let final_run = match last {
        Some(out) if converged => out,
        _ => job::run(&calibrated, &mut Bar::new(quiet, "best iteration"))?,
    };
    output::write_run(
        &written.join("run"),
        &calibrated,
        &final_run,
        t0.elapsed().as_secs_f64(),
    )
    .context("writing the calibrated run")?;
    println!(
        "{} after {} iterations: {}\ncalibrated scene in {}",
        if converged {
            "converged"
        } else {
            "did not converge"
        },
        history.len(),
        history
            .last()
            .map(|i| format!("UCS {:.2} MPa, E {:.3} GPa", i.ucs_mpa, i.young_gpa))
            .unwrap_or_default(),
        written.join("calibrated.ron").display()
    );
    if !converged {
        anyhow::bail!(
            "calibration did not reach {:.1} % in {max_iterations} iterations",
            100.0 * tolerance
        );
    }
    Ok(())
}

/// Runs each (name, scene) into DIR/name, `parallel` at a time, skipping those already complete
/// (a killed study resumes), with a progress bar and one line per finished run.
fn run_scenarios(
    dir: &Path,
    what: &str,
    jobs: &[(String, &Scene)],
    parallel: usize,
    quiet: bool,
) -> Result<()> {
    use rayon::prelude::*;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let complete = |name: &str| dir.join(name).join("summary.json").exists();
    let todo: Vec<_> = jobs.iter().filter(|(n, _)| !complete(n)).collect();
    eprintln!(
        "{what}: {} runs, {} already complete in {}, {parallel} at a time",
        jobs.len(),
        jobs.len() - todo.len(),
        dir.display(),
    );
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(jobs.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs [{elapsed_precise}, eta {eta}] {msg}",
        )
        .expect("valid template"),
    );
    bar.set_position((jobs.len() - todo.len()) as u64);
    // One line per finished run: above the bar on a terminal, plain lines in a log.
    let say = |line: String| {
        if bar.is_hidden() {
            eprintln!("{line}");
        } else {
            bar.println(line);
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(parallel)
        .thread_name(|k| format!("scenario-{k}"))
        .build()?;
    let failures: Vec<String> = pool.install(|| {
        todo.par_iter()
            .filter_map(|(name, scene)| {
                let t = Instant::now();
                let run = job::run(scene, &mut job::Silent)
                    .map_err(anyhow::Error::from)
                    .and_then(|out| {
                        output::write_run(&dir.join(name), scene, &out, t.elapsed().as_secs_f64())?;
                        Ok(out)
                    });
                bar.inc(1);
                match run {
                    Ok(out) => {
                        let r = &out.results;
                        say(format!(
                            "{name}: UCS {:.1} MPa, E {:.2} GPa, CIS {}, cracks {}/{} matrix, {}/{} joint, {} particles ({:.0} s)",
                            r.ucs / MPA,
                            r.young_tangent / 1e9,
                            r.cis.map(|v| format!("{:.1} MPa", v / MPA)).unwrap_or("-".into()),
                            r.cracks_tensile,
                            r.cracks_shear,
                            r.cracks_joint_tensile,
                            r.cracks_joint_shear,
                            out.specimen.model.particles.len(),
                            t.elapsed().as_secs_f64()
                        ));
                        None
                    }
                    Err(e) => Some(format!("{name}: {e:#}")),
                }
            })
            .collect()
    });
    bar.finish_and_clear();
    if !failures.is_empty() {
        anyhow::bail!("{} runs failed:\n{}", failures.len(), failures.join("\n"));
    }
    Ok(())
}

fn cmd_sweep(path: &Path, dir: &Path, style: Option<&Style>, quiet: bool) -> Result<()> {
    let base = load_scene(path)?;
    let file = path.display().to_string();
    let Some(sweep) = base.sweep.clone() else {
        return Err(InputError::NoSweep(file).into());
    };
    let scenarios = rockdem::studies::sweep::scenarios(&base, &file).map_err(InputError::from)?;
    let t0 = Instant::now();
    let jobs: Vec<(String, &Scene)> = scenarios
        .iter()
        .map(|s| (s.name.clone(), &s.scene))
        .collect();
    run_scenarios(
        dir,
        &format!("{}: {} = …", base.name, sweep.field),
        &jobs,
        sweep.parallel,
        quiet,
    )?;
    let rows = output::write_sweep_table(&dir.join("sweep.csv"), &sweep.field, &scenarios, dir)?;
    output::write_sweep_pictures(dir, &base, &sweep, &scenarios, &rows)?;
    println!(
        "{} scenarios in {:.0} s; table {}, plots {} and {}",
        scenarios.len(),
        t0.elapsed().as_secs_f64(),
        dir.join("sweep.csv").display(),
        dir.join("sweep.png").display(),
        dir.join("cracks_sheet.png").display()
    );
    let Some(style) = style else {
        return Ok(());
    };
    // Every scenario's failure.png at one camera and scale, and the sheet of them.
    let mut renderer = open_renderer().map_err(PicturesMissing)?;
    let runs: Vec<LabelledRun> = scenarios
        .iter()
        .zip(output::sweep_labels(&sweep, &rows))
        .map(|(s, label)| LabelledRun {
            dir: dir.join(&s.name),
            label,
        })
        .collect();
    let sheet = dir.join("failure_sheet.png");
    let title = format!("{}: failure patterns ({})", base.name, legend_words());
    let missing = render_runs(
        &mut renderer,
        &runs,
        style,
        FAILURE_FILE,
        &Sheet {
            path: &sheet,
            title: &title,
            columns: sheet_columns(runs.len()),
            cell_px: 400,
        },
    )
    .map_err(|e| PicturesMissing(format!("{e:#}")))?;
    for m in &missing {
        eprintln!(
            "warning: {} missing (finished by an older rockdem); left out of the sheet",
            m.display()
        );
    }
    println!("failure pictures drawn; sheet {}", sheet.display());
    Ok(())
}

fn cmd_rev(path: &Path, dir: &Path, style: Option<&Style>, quiet: bool) -> Result<()> {
    use rockdem::studies::rev::{
        directional_ucs, mean_pairwise_similarity, pattern_rev, property_revs,
        resolution_scenarios, scenarios, RevRow, RevScenario,
    };
    let base = load_scene(path)?;
    let Some(spec) = base.rev.clone() else {
        return Err(InputError::NoRev(path.display().to_string()).into());
    };
    let runs = scenarios(&base);
    let checks = resolution_scenarios(&base);
    let t0 = Instant::now();
    let jobs: Vec<(String, &Scene)> = runs
        .iter()
        .chain(&checks)
        .map(|r| (r.name.clone(), &r.scene))
        .collect();
    run_scenarios(
        dir,
        &format!(
            "{}: {} sizes × {} orientations × {} realisations{}",
            base.name,
            spec.sizes_m.len(),
            spec.orientations_deg.len(),
            spec.realisations,
            spec.resolution
                .as_ref()
                .map(|r| format!(", and {} m at {} resolutions", r.size_m, r.particles.len()))
                .unwrap_or_default()
        ),
        &jobs,
        spec.parallel,
        quiet,
    )?;
    let row_of = |r: &RevScenario| -> Result<RevRow> {
        let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
            dir.join(&r.name).join("summary.json"),
        )?)?;
        let num = |k: &str| summary.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
        let count = |k: &str| summary.get(k).and_then(|v| v.as_u64()).unwrap_or(0) as usize;
        Ok(RevRow {
            size_m: r.size_m,
            orientation_deg: r.orientation_deg,
            realisation: r.realisation + 1,
            particles: count("particles"),
            young_gpa: num("young_gpa"),
            ucs_mpa: num("ucs_mpa"),
            cis_mpa: num("cis_mpa"),
            cracks_tensile: count("cracks_tensile"),
            cracks_shear: count("cracks_shear"),
            cracks_joint_tensile: count("cracks_joint_tensile"),
            cracks_joint_shear: count("cracks_joint_shear"),
        })
    };
    let rows = runs.iter().map(row_of).collect::<Result<Vec<_>>>()?;
    let check_rows = checks.iter().map(row_of).collect::<Result<Vec<_>>>()?;
    for (file, rows) in [("rev.csv", &rows), ("resolution.csv", &check_rows)] {
        if rows.is_empty() {
            continue;
        }
        let mut w = csv::Writer::from_path(dir.join(file))?;
        for r in rows {
            w.serialize(r)?;
        }
        w.flush()?;
    }
    let c = &spec.criteria;
    let props = property_revs(&rows, c);
    // Failure patterns: per size, the orientations of each realisation compared pairwise, the
    // mean over realisations.
    let mut by_size = Vec::new();
    for &size in &spec.sizes_m {
        let mut sims = Vec::new();
        for real in 0..spec.realisations {
            let mut patterns = Vec::new();
            for r in runs
                .iter()
                .filter(|r| r.size_m == size && r.realisation == real)
            {
                patterns.push(output::read_pattern(&dir.join(&r.name))?.0);
            }
            sims.push(mean_pairwise_similarity(&patterns));
        }
        by_size.push((size, sims.iter().sum::<f64>() / sims.len().max(1) as f64));
    }
    let pattern = pattern_rev(&by_size, c);
    // Directional UCS at 6 m (the paper's) and at the REV by UCS (or, when none is reached, the
    // largest size).
    let largest = spec.sizes_m.iter().copied().fold(f64::NAN, f64::max);
    let mut polar = Vec::new();
    if let Some(d) = directional_ucs(&rows, 6.0) {
        polar.push(("6 m (the paper's REV)".to_string(), d));
    }
    let (rev_size, rev_label) = match props[1].rev_m {
        Some(s) => (s, format!("{s} m (REV by UCS)")),
        None => (largest, format!("{largest} m (largest; no REV by UCS)")),
    };
    if rev_size != 6.0 {
        if let Some(d) = directional_ucs(&rows, rev_size) {
            polar.push((rev_label, d));
        }
    }
    // The resolution check per particle count: mean and sd over orientations and realisations.
    let resolution: Vec<serde_json::Value> = spec
        .resolution
        .iter()
        .flat_map(|res| res.particles.iter().map(move |&n| (res.size_m, n)))
        .map(|(size, n)| {
            let pick: Vec<&RevRow> = checks
                .iter()
                .zip(&check_rows)
                .filter(|(s, _)| s.particles == n)
                .map(|(_, r)| r)
                .collect();
            let stat = |get: fn(&RevRow) -> f64| {
                let v: Vec<f64> = pick
                    .iter()
                    .map(|r| get(r))
                    .filter(|v| v.is_finite())
                    .collect();
                rockdem::studies::rev::mean_sd(&v)
            };
            let (e, e_sd) = stat(|r| r.young_gpa);
            let (u, u_sd) = stat(|r| r.ucs_mpa);
            let (ci, ci_sd) = stat(|r| r.cis_mpa);
            let (p, _) = stat(|r| r.particles as f64);
            serde_json::json!({
                "size_m": size, "particles_requested": n, "particles_mean": p,
                "young_gpa": [e, e_sd], "ucs_mpa": [u, u_sd], "cis_mpa": [ci, ci_sd],
                "specimens": pick.len(),
            })
        })
        .collect();
    let report = serde_json::json!({
        "criteria": c,
        "properties": props,
        "pattern_similarity_by_size": by_size,
        "pattern_rev_m": pattern,
        "directional_ucs": polar.iter().map(|(l, d)| serde_json::json!({"label": l, "ucs": d})).collect::<Vec<_>>(),
        "resolution": resolution,
        "hoek_brown_mass_ucs_mpa": spec.intact_ucs_mpa.map(|ci| {
            [40.0, 50.0, 60.0, 70.0, 80.0]
                .iter()
                .map(|&gsi| serde_json::json!({"gsi": gsi, "ucs_mpa": rockdem::studies::rev::hoek_brown_mass_ucs(ci, gsi)}))
                .collect::<Vec<_>>()
        }),
        "paper": {
            "rev_from_properties_m": 6.0, "rev_from_failure_patterns_m": 9.0,
            "young_gpa_6m_120deg": 12.38, "ucs_mpa_6m_120deg": 53.86,
            "directional_ucs_6m_mpa": [52.1, 53.86], "ratio_6m": 1.03,
            "directional_ucs_9m_mpa": [50.73, 55.62], "ratio_9m": 1.10,
        },
        "runs": rows.len(),
        "wall_s": t0.elapsed().as_secs_f64(),
    });
    output::write_json(&dir.join("rev.json"), &report)?;
    let orientation_index = |o: f64| {
        spec.orientations_deg
            .iter()
            .position(|&x| x == o)
            .unwrap_or(0)
    };
    let panels: Vec<rockdem::io::plot::RevPanel> = props
        .iter()
        .zip([("E", "GPa"), ("UCS", "MPa"), ("CIS", "MPa")])
        .map(|(p, (name, unit))| rockdem::io::plot::RevPanel {
            name,
            unit,
            samples: rows
                .iter()
                .map(|r| {
                    let v = match name {
                        "E" => r.young_gpa,
                        "UCS" => r.ucs_mpa,
                        _ => r.cis_mpa,
                    };
                    (r.size_m, v, orientation_index(r.orientation_deg))
                })
                .collect(),
            mean_sd: p.by_size.iter().map(|b| (b.0, b.1, b.2)).collect(),
            rev_m: p.rev_m,
        })
        .collect();
    rockdem::io::plot::rev_png(
        &dir.join("rev.png"),
        &format!(
            "{}: scale effect, {} realisation(s) per size",
            base.name, spec.realisations
        ),
        "specimen size (m)",
        &spec.orientations_deg,
        &panels,
    )?;
    if !polar.is_empty() {
        rockdem::io::plot::polar_png(
            &dir.join("rev_polar.png"),
            &format!(
                "{}: directional UCS (MPa) by specimen rotation θ",
                base.name
            ),
            &polar,
        )?;
    }
    if let Some(res) = &spec.resolution {
        let panels: Vec<rockdem::io::plot::RevPanel> =
            [("E", "GPa"), ("UCS", "MPa"), ("CIS", "MPa")]
                .into_iter()
                .map(|(name, unit)| {
                    let get = |r: &RevRow| match name {
                        "E" => r.young_gpa,
                        "UCS" => r.ucs_mpa,
                        _ => r.cis_mpa,
                    };
                    rockdem::io::plot::RevPanel {
                        name,
                        unit,
                        samples: check_rows
                            .iter()
                            .map(|r| {
                                (
                                    r.particles as f64,
                                    get(r),
                                    orientation_index(r.orientation_deg),
                                )
                            })
                            .collect(),
                        mean_sd: res
                            .particles
                            .iter()
                            .map(|&n| {
                                let sel: Vec<&RevRow> = checks
                                    .iter()
                                    .zip(&check_rows)
                                    .filter(|(s, _)| s.particles == n)
                                    .map(|(_, r)| r)
                                    .collect();
                                let v: Vec<f64> = sel
                                    .iter()
                                    .map(|r| get(r))
                                    .filter(|v| v.is_finite())
                                    .collect();
                                let x = sel.iter().map(|r| r.particles as f64).sum::<f64>()
                                    / sel.len().max(1) as f64;
                                let (m, sd) = rockdem::studies::rev::mean_sd(&v);
                                (x, m, sd)
                            })
                            .collect(),
                        rev_m: None,
                    }
                })
                .collect();
        rockdem::io::plot::rev_png(
            &dir.join("resolution.png"),
            &format!("{}: resolution check at {} m", base.name, res.size_m),
            "particles per specimen",
            &spec.orientations_deg,
            &panels,
        )?;
    }
    for (label, d) in &polar {
        println!(
            "directional UCS at {label}: {:.1}–{:.1} MPa, max/min {:.2}, principal θ = {:.0}° (paper at 6 m: 52.1–53.86 MPa, 1.03; at 9 m: 50.73–55.62, 1.10)",
            d.min_mpa, d.max_mpa, d.ratio, d.principal_deg
        );
    }
    let show = |v: Option<f64>| v.map(|s| format!("{s} m")).unwrap_or("not reached".into());
    println!(
        "{} runs in {:.0} s; REV from E {}, from UCS {}, from CIS {}, from failure patterns {} (paper: 6 m from the properties, 9 m from the patterns)\ntable {}, plot {}, report {}",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        show(props[0].rev_m),
        show(props[1].rev_m),
        show(props[2].rev_m),
        show(pattern),
        dir.join("rev.csv").display(),
        dir.join("rev.png").display(),
        dir.join("rev.json").display()
    );
    let Some(style) = style else {
        return Ok(());
    };
    // Per size, the first realisation across orientations, at one camera and scale.
    let mut renderer = open_renderer().map_err(PicturesMissing)?;
    for &size in &spec.sizes_m {
        let sheet_runs: Vec<LabelledRun> = runs
            .iter()
            .zip(&rows)
            .filter(|(r, _)| r.size_m == size && r.realisation == 0)
            .map(|(r, row)| LabelledRun {
                dir: dir.join(&r.name),
                label: format!("θ = {}°: UCS {:.1} MPa", r.orientation_deg, row.ucs_mpa),
            })
            .collect();
        let sheet = dir.join(format!("failure_sheet_{size}m.png"));
        let title = format!(
            "{} m, realisation 1: failure patterns ({})",
            size,
            legend_words()
        );
        render_runs(
            &mut renderer,
            &sheet_runs,
            style,
            FAILURE_FILE,
            &Sheet {
                path: &sheet,
                title: &title,
                columns: sheet_runs.len().max(1),
                cell_px: 360,
            },
        )
        .map_err(|e| PicturesMissing(format!("{e:#}")))?;
    }
    println!("failure sheets drawn per size in {}", dir.display());
    Ok(())
}

fn cmd_dfn(path: &Path, dir: &Path) -> Result<()> {
    use rand::SeedableRng;
    let scene = load_scene(path)?;
    let Some(spec) = scene.dfn.clone() else {
        return Err(InputError::NoDfn(path.display().to_string()).into());
    };
    let domain = glam::DVec2::new(spec.domain_m.0, spec.domain_m.1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(rockdem::scene::DfnSpec::seed(scene.seed));
    let net = rockdem::lab_test::dfn::generate(&spec.sets, glam::DVec2::ZERO, domain, &mut rng);
    let stats = rockdem::lab_test::dfn::statistics(&net, &spec.sets, spec.scan_lines);
    let traces = net.traces_in(net.lo, net.hi);
    let staging = Staging::new(dir)?;
    let mut w = csv::Writer::from_path(staging.path("dfn.csv"))?;
    w.write_record([
        "set", "x1", "y1", "x2", "y2", "dip_deg", "length_m", "throw_m",
    ])?;
    for (j, k) in &traces {
        let f = &net.fractures[*k];
        w.write_record([
            (j.set + 1).to_string(),
            format!("{:.6}", j.a.x),
            format!("{:.6}", j.a.y),
            format!("{:.6}", j.b.x),
            format!("{:.6}", j.b.y),
            format!("{:.4}", f.dip_deg),
            format!("{:.6}", (j.b - j.a).length()),
            format!("{:.6}", f.throw),
        ])?;
    }
    w.flush()?;
    let mut w = csv::Writer::from_path(staging.path("dfn_summary.csv"))?;
    for s in &stats {
        w.serialize(s)?;
    }
    w.flush()?;
    let joints: Vec<rockdem::dem::joints::Joint> = traces.iter().map(|(j, _)| *j).collect();
    rockdem::io::plot::dfn_png(
        &staging.path("dfn.png"),
        &format!(
            "{}: {} traces in {} × {} m",
            scene.name,
            joints.len(),
            domain.x,
            domain.y
        ),
        &joints,
        net.lo,
        net.hi,
        spec.sets.len(),
    )?;
    let inside = |f: &&rockdem::lab_test::dfn::Fracture| {
        f.centre.x >= 0.0 && f.centre.y >= 0.0 && f.centre.x <= domain.x && f.centre.y <= domain.y
    };
    let per_set = |get: fn(&rockdem::lab_test::dfn::Fracture) -> f64| -> Vec<Vec<f64>> {
        (0..spec.sets.len())
            .map(|k| {
                net.fractures
                    .iter()
                    .filter(|f| f.set as usize == k)
                    .filter(inside)
                    .map(get)
                    .collect()
            })
            .collect()
    };
    rockdem::io::plot::dfn_statistics_png(
        &staging.path("dfn_statistics.png"),
        &format!("{}: fracture sets", scene.name),
        &per_set(|f| f.dip_deg),
        &per_set(|f| f.length),
    )?;
    let written = staging.commit()?;
    println!("set  count   P10 (asked)     P21   dip mean/sd (asked)        length mean/sd (asked)    spacing mean/sd (asked)");
    for s in &stats {
        println!(
            "{:>3} {:>6} {:>5.2} ({:>4.2}) {:>7.2}   {:>6.2}/{:<5.2} ({:.2}/{:.2})   {:>5.2}/{:<4.2} ({:.2}/{:.2})   {:>5.2}/{:<4.2} ({:.2}/{:.2})",
            s.set + 1,
            s.count,
            s.p10,
            s.requested_density_per_m,
            s.p21,
            s.dip_mean_deg,
            s.dip_sd_deg,
            s.requested_dip_mean_deg,
            s.requested_dip_sd_deg,
            s.length_mean_m,
            s.length_sd_m,
            s.requested_length_mean_m,
            s.requested_length_sd_m,
            s.spacing_mean_m,
            s.spacing_sd_m,
            s.requested_spacing_mean_m,
            s.requested_spacing_sd_m
        );
    }
    println!("results in {}", written.display());
    Ok(())
}

/// A synthetic bonded packing of about `n` disks for timing the renderer: a jittered triangular
/// lattice 1:2 tall with Heishan's radius spread, three bonds per disk, 5 % of them broken.
fn bench_snapshot(n: usize) -> rockdem::lab_test::snapshot::Snapshot {
    use rand::{Rng, SeedableRng};
    use rockdem::lab_test::snapshot::{CrackSegment, Snapshot};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let cols = ((n as f64 / 2.0 / 0.866).sqrt()).round().max(2.0) as usize;
    let rows = n.div_ceil(cols);
    let d = 1.0e-3f32;
    let index = |r: usize, c: usize| (r * cols + c) as u32;
    let mut snap = Snapshot::default();
    for r in 0..rows {
        for c in 0..cols {
            let x = (c as f32 + 0.5 * (r % 2) as f32) * d + rng.random_range(-0.05..0.05) * d;
            let y = r as f32 * 0.866 * d;
            snap.pos.push([x, y]);
            snap.radius.push(0.5 * d * rng.random_range(0.75..1.0));
        }
    }
    let count = snap.pos.len();
    snap.rotation = vec![0.0; count];
    snap.displacement = (0..count).map(|i| snap.pos[i][1] * 1e-3).collect();
    snap.mean_stress = (0..count).map(|_| rng.random_range(-2e7..1e8)).collect();
    snap.broken_bonds = vec![0; count];
    for r in 0..rows {
        for c in 0..cols {
            let i = index(r, c);
            // Triangular lattice, odd rows shifted right: the right neighbour and the two above.
            let mut pairs = vec![];
            if c + 1 < cols {
                pairs.push(index(r, c + 1));
            }
            if r + 1 < rows {
                pairs.push(index(r + 1, c));
                let other = if r % 2 == 0 {
                    c.checked_sub(1)
                } else {
                    Some(c + 1)
                };
                if let Some(o) = other.filter(|&o| o < cols) {
                    pairs.push(index(r + 1, o));
                }
            }
            for j in pairs {
                if j as usize >= count {
                    continue;
                }
                if rng.random_bool(0.05) {
                    let (a, b) = (snap.pos[i as usize], snap.pos[j as usize]);
                    let v = [b[0] - a[0], b[1] - a[1]];
                    let l = (v[0] * v[0] + v[1] * v[1]).sqrt().max(1e-9);
                    snap.cracks.push(CrackSegment {
                        centre: [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])],
                        along: [-v[1] / l, v[0] / l],
                        length: d,
                        kind: if rng.random_bool(0.8) {
                            rockdem::dem::bonds::CrackKind::Tensile
                        } else {
                            rockdem::dem::bonds::CrackKind::Shear
                        },
                        step: 0,
                        stress: 0.0,
                    });
                } else {
                    snap.bonds.push([i, j]);
                }
            }
        }
    }
    let w = cols as f64 * d as f64;
    let h = rows as f64 * 0.866 * d as f64;
    snap.box_lo = [-0.5 * d as f64, -0.5 * d as f64];
    snap.box_hi = [w, h];
    snap.walls = vec![
        [[-d, -0.5 * d], [w as f32 + d, -0.5 * d]],
        [[-d, h as f32], [w as f32 + d, h as f32]],
    ];
    snap
}

fn cmd_bench_render(particles: usize, size: u32, frames: usize) -> Result<()> {
    let snap = bench_snapshot(particles);
    let mut r = Offscreen::new().map_err(|e| anyhow::anyhow!("{e}"))?;
    println!("adapter: {}", r.ctx.describe());
    println!(
        "{} particles, {} bonds, {} cracks, {size} px on the long side, {frames} frames",
        snap.pos.len(),
        snap.bonds.len(),
        snap.cracks.len()
    );
    for (name, layers, field) in [
        (
            "particles+cracks+walls",
            "particles,cracks,walls",
            Field::None,
        ),
        ("+ bonds", "particles,bonds,cracks,walls", Field::None),
        (
            "coloured by mean stress",
            "particles,cracks,walls",
            Field::MeanStress,
        ),
    ] {
        let style = Style {
            long_side_px: size,
            layers: Layers::parse(layers).map_err(|e| anyhow::anyhow!(e))?,
            field,
            colormap: ColorMap::for_field(field),
            ..Style::default()
        };
        let camera = rockdem::app::render::Camera::for_snapshot(&snap, &style);
        r.picture(&snap, &style, &camera)?; // warm-up: pipelines, target, buffers
        let creations = r.scene.buffer_creations;
        let mut sum = [0.0f64; 5];
        let tmp = std::env::temp_dir().join("rockdem-bench-frame.png");
        for _ in 0..frames {
            let t = Instant::now();
            let picture = r.picture(&snap, &style, &camera)?;
            let total = t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            rockdem::app::render::frames::write_png(&tmp, &picture)?;
            let png = t.elapsed().as_secs_f64() * 1e3;
            let ft = r.times;
            for (s, v) in
                sum.iter_mut()
                    .zip([total, ft.geometry_ms, ft.draw_ms, ft.readback_ms, png])
            {
                *s += v;
            }
        }
        let _ = std::fs::remove_file(&tmp);
        let k = frames.max(1) as f64;
        println!(
            "{name:>26}: {:.1} ms per picture (geometry {:.1}, upload+draw+wait {:.1}, read-back {:.1}, legend {:.1}); PNG encode+write {:.1} ms; buffers re-created while timing: {}",
            sum[0] / k,
            sum[1] / k,
            sum[2] / k,
            sum[3] / k,
            (sum[0] - sum[1] - sum[2] - sum[3]) / k,
            sum[4] / k,
            r.scene.buffer_creations - creations
        );
    }
    Ok(())
}

fn cmd_bench_live(particles: usize, seconds: f64) -> Result<()> {
    use rockdem::app::live::{Command, Event, LiveRun};
    let scene = bench_scene(particles, None)?;
    let run = LiveRun::start(scene);
    loop {
        match run.next_event(Duration::from_secs(600)) {
            Some(Event::Ready { particles, .. }) => {
                eprintln!("live run of {particles} particles ready; playing for {seconds} s");
                break;
            }
            Some(_) => {}
            None => anyhow::bail!("the live run did not get ready"),
        }
    }
    run.send(Command::Play);
    let mut first: Option<(Instant, u64)> = None;
    let mut last = (Instant::now(), 0u64);
    let t0 = Instant::now();
    let mut particles_n = 0;
    while t0.elapsed().as_secs_f64() < seconds {
        std::thread::sleep(Duration::from_millis(250));
        if let Some(s) = run.snapshots.take() {
            particles_n = s.pos.len();
            let now = (Instant::now(), s.step);
            first.get_or_insert(now);
            last = now;
        }
        let _ = run.events();
    }
    let (t_a, s_a) = first.unwrap_or(last);
    let dt = last.0.duration_since(t_a).as_secs_f64().max(1e-9);
    println!(
        "live run: {:.3e} particle-steps/s over {dt:.1} s ({} steps, {particles_n} particles, snapshots taken 4 a second)",
        particles_n as f64 * (last.1 - s_a) as f64 / dt,
        last.1 - s_a
    );
    Ok(())
}

/// The benchmark's specimen: Heishan material, 1:2 tall, about `particles` disks.
fn bench_scene(particles: usize, joint_spacing: Option<f64>) -> Result<Scene> {
    let mut scene = Scene::from_ron_str("Scene(version: 1, name: \"bench\")", "bench")?;
    // Width:height 1:2 with Heishan's radii: area per particle ≈ π·1.805·Rmin² / (1 − n).
    let n = scene.specimen.porosity;
    let area = particles as f64 * std::f64::consts::PI * 1.805 * scene.specimen.r_min_m.powi(2)
        / (1.0 - n);
    scene.specimen.width_m = (area / 2.0).sqrt();
    scene.specimen.height_m = 2.0 * scene.specimen.width_m;
    if let Some(spacing) = joint_spacing {
        scene.joints.layered = Some(rockdem::scene::LayeredSpec {
            angle_deg: 30.0,
            spacing_m: spacing,
            offset_m: 0.0,
        });
        // Bonded joints as strong as the rock, so that they carry load like the matrix.
        scene.joints.strength_ratio = Some(1.0);
    }
    Ok(scene)
}

fn cmd_bench(particles: usize, steps: u64, joint_spacing: Option<f64>) -> Result<()> {
    let scene = bench_scene(particles, joint_spacing)?;
    eprintln!(
        "building a {:.1} × {:.1} mm specimen of ~{particles} particles …",
        scene.specimen.width_m * 1e3,
        scene.specimen.height_m * 1e3
    );
    let (mut specimen, _) = rockdem::lab_test::specimen::build(&scene, &mut |_| {});
    let model = &mut specimen.model;
    let mut solver = rockdem::lab_test::specimen::solver_for(&scene);
    solver.invalidate();
    let top = model
        .walls
        .iter()
        .position(|w| w.role == rockdem::dem::walls::WallRole::TopPlaten)
        .expect("top platen");
    model.walls[top].vel = glam::DVec2::new(0.0, -scene.loading.platen_velocity_m_s);
    for _ in 0..500 {
        solver.step(model);
    }
    let bonds0 = model.bond_count();
    let rebuilds0 = solver.rebuilds();
    let times0 = solver.pass_times();
    let t0 = Instant::now();
    for _ in 0..steps {
        solver.step(model);
    }
    let s = t0.elapsed().as_secs_f64();
    let t = solver.pass_times();
    let n = model.particles.len();
    let (plain, joints) = (model.contacts.len(), model.joint_contacts.len());
    let plain_active = (0..plain).filter(|&k| model.is_active(k)).count();
    let joint_active = model
        .joint_contacts
        .iter()
        .filter(|c| c.bonded || c.normal_force > 0.0)
        .count();
    let per = |secs: f64, count: usize| {
        if count == 0 {
            "-".to_string()
        } else {
            format!("{:.2}", 1e9 * secs / (count as f64 * steps as f64))
        }
    };
    let joint_s = t.joints - times0.joints;
    let plain_s = t.contacts - times0.contacts - joint_s;
    println!(
        "bench: {n} particles, {bonds0} intact bonds, {plain} grain + {joints} joint contacts in the lists, {steps} steps in {s:.3} s on {} threads\n  {:.3e} particle-steps/s, {:.3e} contact-steps/s; {} neighbour rebuilds\n  time per step: grain contacts {:.0} %, joint contacts {:.0} %, particles {:.0} %, rebuilds {:.0} %\n  wall-clock ns per contact-step (all candidates): grain {}, joint {}; per active (touching or bonded) contact: grain {} ({plain_active}), joint {} ({joint_active})",
        rayon::current_num_threads(),
        n as f64 * steps as f64 / s,
        (plain + joints) as f64 * steps as f64 / s,
        solver.rebuilds() - rebuilds0,
        100.0 * plain_s / s,
        100.0 * joint_s / s,
        100.0 * (t.particles - times0.particles) / s,
        100.0 * (t.rebuild - times0.rebuild) / s,
        per(plain_s, plain),
        per(joint_s, joints),
        per(plain_s, plain_active),
        per(joint_s, joint_active),
    );
    Ok(())
}

/// A progress bar over `total` runs (hidden with --quiet), and the callback that advances it.
fn runs_bar(quiet: bool, total: usize, what: &str) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} programmes [{elapsed_precise}, eta {eta}] {msg}",
        )
        .expect("valid template"),
    );
    bar.set_message(what.to_string());
    bar
}

fn cmd_gap(
    lab: &Path,
    scene: &Path,
    dir: &Path,
    options: &rockdem::studies::gap::study::GapOptions,
    quiet: bool,
) -> Result<()> {
    use rockdem::studies::gap::study::{run_gap, LabData};
    let data = LabData::read(lab).map_err(|e| InputError::Lab(format!("{e:#}")))?;
    let base = load_scene(scene)?;
    // Calibration (≤ 5 iterations), the library (its configurations and 2 knob runs) and the
    // winner's re-runs (raw and re-calibrated), in programmes.
    let total = options.seeds * (5 + 2) + options.library_seeds().runs();
    let bar = runs_bar(quiet, total, "gap diagnosis");
    let progress = |name: &str| {
        bar.inc(1);
        bar.set_message(name.to_string());
    };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let report = run_gap(&data, lab, &base, dir, options, &progress)?;
    bar.finish_and_clear();
    rockdem::studies::gap::report::write_gap(dir, &report)?;
    println!(
        "verdict: {} (confidence {:.2}); held-out χ² {:.1}{}\nreport {}",
        report.diagnosis.verdict.label(),
        report.diagnosis.confidence,
        report.chi2_before,
        report
            .chi2_after_rerun
            .map(|c| format!(" → {c:.1} with the effect (re-run, re-calibrated)"))
            .unwrap_or_default(),
        dir.join("gap.md").display()
    );
    Ok(())
}

fn cmd_gap_selftest(
    scene: Option<&Path>,
    seed: Option<u64>,
    dir: &Path,
    options: &rockdem::studies::gap::study::GapOptions,
    plan: rockdem::studies::gap::study::SelftestPlan,
    quiet: bool,
) -> Result<()> {
    let mut base = match scene {
        Some(p) => load_scene(p)?,
        None => Scene::from_ron_str("Scene(version: 1, name: \"heishan (Table 1)\")", "built-in")
            .expect("the built-in scene is valid"),
    };
    if let Some(s) = seed {
        base.seed = s;
    }
    let total = options.library_seeds().runs() + plan.case_runs();
    let bar = runs_bar(quiet, total, "gap self-test");
    let progress = |name: &str| {
        bar.inc(1);
        bar.set_message(name.to_string());
    };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let report = rockdem::studies::gap::study::run_selftest(&base, dir, options, plan, &progress)?;
    bar.finish_and_clear();
    rockdem::studies::gap::report::write_selftest(dir, &report)?;
    println!(
        "top-1 accuracy {:.0} % over {} scoring cases; no-effect correct {:.0} %, false positives {:.0} %, foreign → unexplained {:.0} %; held-out χ² {:.1} → {:.1}\nreport {}",
        100.0 * report.top1_accuracy,
        report.scoring_cases,
        100.0 * report.no_effect_correct,
        100.0 * report.false_positive_rate,
        100.0 * report.foreign_unexplained,
        report.shrink_before,
        report.shrink_after,
        dir.join("selftest.md").display()
    );
    Ok(())
}
