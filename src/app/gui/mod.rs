//! The desktop GUI: watch a specimen fail live, steer the test, inspect the fracture network.
//!
//! `rockdem gui [SCENE]` opens an eframe window. The DEM runs on the live run's solver thread
//! (`live`); this module only sends it commands, drains its events into curves (`state`), and
//! takes the newest snapshot when one has come. The specimen is drawn by the same
//! `render::SceneRenderer` as the offscreen pictures, through egui's wgpu paint callback; the
//! plots are egui_plot; the fracture inspector is `inspector`. Nothing here ever waits on the
//! solver, so the window stays responsive whatever the solver does, and the solver runs flat out
//! whether the window is drawn or not.

pub mod inspector;
mod panels;
pub mod state;
mod viewport;

use crate::app::live::{Event, LiveRun, Request, Speed};
use crate::app::render::{ColorMap, DrawList, Offscreen, SceneRenderer, Style};
use crate::dem::bonds::CrackKind;
use crate::io::palette;
use crate::lab_test::measurement::CompressionResults;
use crate::lab_test::snapshot::{Field, Snapshot};
use crate::scene::{Scene, MPA};
use eframe::egui;
use eframe::egui_wgpu;
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoints, Points};
use state::{light, pick_crack, pick_particle, Curves, Light, Params, View};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How the GUI is started.
#[derive(Debug, Clone, Default)]
pub struct GuiOptions {
    pub scene: Option<PathBuf>,
    /// Play as soon as the specimen is built.
    pub play: bool,
    /// Save a screenshot of the window here once the test has run `screenshot_after_steps` steps
    /// (or finished), then close: the smoke test and the README's pictures.
    pub screenshot: Option<PathBuf>,
    pub screenshot_after_steps: u64,
    /// Open the fracture inspector at start.
    pub inspector: bool,
    /// Measure frames per second over this many seconds of playing, print them, and close.
    pub bench_s: Option<f64>,
    /// Redraw cap, frames per second (default: 60, or `SOFTWARE_FPS` on a software adapter).
    pub max_fps: Option<f64>,
}

/// The default redraw cap on a software rasteriser (llvmpipe), which shares the solver's cores.
pub const SOFTWARE_FPS: f64 = 4.0;

/// Why the window could not open, or a scene could not be loaded into it.
#[derive(Debug, thiserror::Error)]
pub enum GuiError {
    #[error("cannot read scene file {}: {source}", path.display())]
    Read {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error("the GUI could not start: {0}")]
    Start(String),
}

/// Opens the window and runs until it is closed.
pub fn run(opts: GuiOptions) -> Result<(), GuiError> {
    let scene = match &opts.scene {
        Some(p) => load(p)?,
        None => default_scene(),
    };
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1500.0, 920.0])
            .with_title(format!("rockdem — {}", scene.name)),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "rockdem",
        native,
        Box::new(move |cc| Ok(Box::new(App::new(cc, scene, opts)))),
    )
    .map_err(|e| GuiError::Start(e.to_string()))
}

fn load(path: &Path) -> Result<Scene, GuiError> {
    let text = std::fs::read_to_string(path).map_err(|source| GuiError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(Scene::from_ron_str(&text, &path.display().to_string())?)
}

fn default_scene() -> Scene {
    Scene::from_ron_str("Scene(version: 1, name: \"default\")", "built-in default")
        .expect("the defaults are a valid scene")
}

/// Scene files offered by the picker: `scenes/*.ron` under the working directory.
pub fn scene_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

struct App {
    /// Seconds between redraws at most (1 / `max_fps`), shared with the solver thread's waker.
    repaint_period: Arc<AtomicU64>,
    live: LiveRun,
    scene: Scene,
    scene_files: Vec<PathBuf>,
    picked: Option<PathBuf>,
    params: Params,
    input_error: Option<String>,
    // What the solver reported.
    status: String,
    playing: bool,
    ready: bool,
    particles: usize,
    bonds: usize,
    seconds_per_step: f64,
    curves: Curves,
    results: Option<CompressionResults>,
    messages: Vec<String>,
    // The picture.
    snap: Option<Snapshot>,
    geometry: Arc<DrawList>,
    geometry_dirty: bool,
    style: Style,
    view: Option<View>,
    /// The viewport's size in points when last drawn (an export keeps its framing).
    last_viewport: (f64, f64),
    can_draw: bool,
    export_path: String,
    export_message: Option<String>,
    exporter: Option<Offscreen>,
    // Controls.
    speed_max: bool,
    steps_per_frame: u64,
    step_count: u64,
    velocity: f64,
    damping: f64,
    show_inspector: bool,
    /// Redraws per second at most while nothing is touched (input always redraws at once).
    max_fps: f64,
    // Scripted runs (smoke test, benchmark).
    opts: GuiOptions,
    shot_requested: bool,
    shot_done: Arc<AtomicBool>,
    bench: Option<(Instant, u64, u64)>,
    frames: u64,
}

impl App {
    fn new(cc: &eframe::CreationContext<'_>, scene: Scene, opts: GuiOptions) -> App {
        // Light, like the offscreen pictures and the paper's figures; dark joint sets stay legible.
        cc.egui_ctx.set_visuals(egui::Visuals::light());
        let mut software = false;
        let can_draw = match &cc.wgpu_render_state {
            Some(rs) => {
                let renderer = SceneRenderer::new(&rs.device, rs.target_format);
                rs.renderer.write().callback_resources.insert(renderer);
                let info = rs.adapter.get_info();
                eprintln!(
                    "GUI drawing on {} — {:?}, {:?}",
                    info.name, info.backend, info.device_type
                );
                software = info.device_type == egui_wgpu::wgpu::DeviceType::Cpu;
                true
            }
            None => false,
        };
        // A software rasteriser draws on the solver's cores: redraw less often there.
        let max_fps = opts
            .max_fps
            .unwrap_or(if software { SOFTWARE_FPS } else { 60.0 });
        // The solver thread wakes the window for its events; the redraw keeps to the cap.
        let repaint_period = Arc::new(AtomicU64::new((1.0 / max_fps.max(0.5)).to_bits()));
        let waker: crate::app::live::Waker = {
            let (ctx, period) = (cc.egui_ctx.clone(), repaint_period.clone());
            Box::new(move || {
                let s = f64::from_bits(period.load(Ordering::Relaxed));
                ctx.request_repaint_after(std::time::Duration::from_secs_f64(s));
            })
        };
        let live = LiveRun::start_waking(scene.clone(), Some(waker));
        App {
            live,
            repaint_period,
            params: Params::of(&scene),
            velocity: scene.loading.platen_velocity_m_s,
            damping: scene.solver.local_damping,
            scene_files: scene_files(Path::new("scenes")),
            picked: opts.scene.clone(),
            scene,
            input_error: None,
            status: "building the specimen".into(),
            playing: false,
            ready: false,
            particles: 0,
            bonds: 0,
            seconds_per_step: 0.0,
            curves: Curves::default(),
            results: None,
            messages: Vec::new(),
            snap: None,
            geometry: Arc::new(DrawList::default()),
            geometry_dirty: true,
            style: Style::default(),
            view: None,
            last_viewport: (800.0, 800.0),
            can_draw,
            export_path: "rockdem_view.png".into(),
            export_message: None,
            exporter: None,
            speed_max: true,
            steps_per_frame: 200,
            step_count: 1000,
            show_inspector: opts.inspector,
            max_fps,
            opts,
            shot_requested: false,
            shot_done: Arc::new(AtomicBool::new(false)),
            bench: None,
            frames: 0,
        }
    }

    /// Drains the solver's events and takes its newest snapshot.
    fn poll(&mut self) {
        for e in self.live.events() {
            match e {
                Event::Genesis(stage) => self.status = format!("genesis: {stage:?}"),
                Event::Ready {
                    scene,
                    particles,
                    bonds,
                    ..
                } => {
                    self.ready = true;
                    self.particles = particles;
                    self.bonds = bonds;
                    self.status = "ready at step 0".into();
                    self.curves = Curves::default();
                    self.results = None;
                    self.view = None;
                    self.velocity = scene.loading.platen_velocity_m_s;
                    self.damping = scene.solver.local_damping;
                    self.scene = *scene;
                    if self.opts.play || self.opts.bench_s.is_some() {
                        self.live.send(Request::Play);
                    }
                }
                Event::Row(r) => self.curves.push_row(r),
                Event::Cracks(c) => self.curves.push_cracks(&c),
                Event::Rate { seconds_per_step } => self.seconds_per_step = seconds_per_step,
                Event::Playing(p) => {
                    self.playing = p;
                    if self.results.is_none() {
                        self.status = if p { "running" } else { "paused" }.into();
                    }
                }
                Event::Warning(w) => self.messages.push(format!("warning: {w}")),
                Event::Error(e) => self.messages.push(format!("error: {e}")),
                Event::Finished(r) => {
                    self.status = format!("finished: UCS {:.1} MPa", r.peak_stress / MPA);
                    self.results = Some(*r);
                }
            }
        }
        if let Some(s) = self.live.snapshots.take() {
            self.snap = Some(s);
            self.geometry_dirty = true;
        }
    }

    fn load_scene(&mut self, scene: Scene) {
        self.ready = false;
        self.status = "building the specimen".into();
        self.params = Params::of(&scene);
        self.live.send(Request::Load(Box::new(scene)));
    }
}

impl App {
    /// The smoke test's screenshot and the benchmark's clock.
    fn scripted(&mut self, ctx: &egui::Context) {
        if let (Some(path), false) = (&self.opts.screenshot, self.shot_requested) {
            let due = self.results.is_some()
                || self
                    .snap
                    .as_ref()
                    .is_some_and(|s| s.step >= self.opts.screenshot_after_steps && self.ready);
            if due {
                self.shot_requested = true;
                self.live.send(Request::Pause);
                let path = path.clone();
                let done = self.shot_done.clone();
                ctx.request_screenshot(move |image| {
                    let [w, h] = image.size;
                    let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
                    let saved = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
                        .map(|img| crate::app::render::frames::write_png(&path, &img));
                    match saved {
                        Some(Ok(())) => eprintln!("screenshot {}", path.display()),
                        Some(Err(e)) => eprintln!("error: screenshot not saved: {e:#}"),
                        None => eprintln!("error: screenshot has the wrong size"),
                    }
                    done.store(true, Ordering::SeqCst);
                });
            }
        }
        if self.shot_done.load(Ordering::SeqCst) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if let Some(limit) = self.opts.bench_s {
            if self.playing && self.bench.is_none() {
                let step = self.snap.as_ref().map_or(0, |s| s.step);
                self.bench = Some((Instant::now(), self.frames, step));
            }
            if let Some((t0, f0, s0)) = self.bench {
                let t = t0.elapsed().as_secs_f64();
                if t >= limit || self.results.is_some() {
                    let steps = self.snap.as_ref().map_or(0, |s| s.step) - s0;
                    println!(
                        "GUI: {:.1} frames/s (cap {} fps) over {t:.1} s with {} particles; solver {:.3e} particle-steps/s ({} steps)",
                        (self.frames - f0) as f64 / t,
                        self.max_fps,
                        self.particles,
                        self.particles as f64 * steps as f64 / t,
                        steps
                    );
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    self.opts.bench_s = None;
                }
            }
        }
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frames += 1;
        self.poll();
        let ctx = ui.ctx().clone();
        egui::Panel::top("toolbar").show(ui, |ui| self.toolbar(ui));
        egui::Panel::left("run")
            .resizable(true)
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.run_panel(ui));
            });
        egui::Panel::right("plots")
            .resizable(true)
            .default_size(430.0)
            .show(ui, |ui| self.plots(ui));
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui));
        if self.show_inspector {
            let mut open = true;
            egui::Window::new("Fracture inspector")
                .open(&mut open)
                .default_size([640.0, 620.0])
                .show(&ctx, |ui| {
                    inspector::show(ui, self.snap.as_ref(), &self.scene);
                });
            self.show_inspector = open;
        }
        self.scripted(&ctx);
        // The solver publishes ~30 snapshots a second; draw them at most `max_fps` times a second
        // (input is handled, and redrawn, at once whatever the cap). Paused or finished, nothing
        // moves: the solver thread's waker brings its events, and the window otherwise sleeps
        // (a redraw each 5 s in case; a frame on llvmpipe costs ~0.13 CPU-s).
        let period = 1.0 / self.max_fps.max(0.5);
        self.repaint_period
            .store(period.to_bits(), Ordering::Relaxed);
        let busy = self.playing || !self.ready;
        let period = if busy { period } else { period.max(5.0) };
        ctx.request_repaint_after(std::time::Duration::from_secs_f64(period));
    }
}
