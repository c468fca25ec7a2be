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
pub mod state;

use crate::app::live::{Command, Event, LiveRun, Speed};
use crate::app::render::{ColorMap, Geometry, Offscreen, SceneRenderer, Style};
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

/// The paint callback: uploads the instance lists and draws them in egui's render pass.
struct ViewportPaint {
    geometry: Arc<Geometry>,
    camera: crate::app::render::Camera,
    outline_px: f32,
}

impl egui_wgpu::CallbackTrait for ViewportPaint {
    fn prepare(
        &self,
        device: &egui_wgpu::wgpu::Device,
        queue: &egui_wgpu::wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut egui_wgpu::wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<egui_wgpu::wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<SceneRenderer>() {
            let size = (self.camera.width as f32, self.camera.height as f32);
            r.prepare(
                device,
                queue,
                &self.geometry,
                &self.camera,
                size,
                self.outline_px,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut egui_wgpu::wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<SceneRenderer>() {
            r.paint(pass);
        }
    }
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
    geometry: Arc<Geometry>,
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
            geometry: Arc::new(Geometry::default()),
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
                        self.live.send(Command::Play);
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
        self.live.send(Command::Load(Box::new(scene)));
    }

    fn toolbar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let label = if self.playing { "Pause" } else { "Play" };
            if ui
                .add_enabled(self.ready, egui::Button::new(label))
                .clicked()
            {
                self.live.send(if self.playing {
                    Command::Pause
                } else {
                    Command::Play
                });
            }
            if ui
                .add_enabled(self.ready && !self.playing, egui::Button::new("Step"))
                .on_hover_text("run this many test steps, then pause")
                .clicked()
            {
                self.live.send(Command::Step(self.step_count));
            }
            ui.add(
                egui::DragValue::new(&mut self.step_count)
                    .range(1..=1_000_000)
                    .suffix(" steps"),
            );
            if ui
                .add_enabled(self.ready, egui::Button::new("Reset"))
                .clicked()
            {
                self.ready = false;
                self.live.send(Command::Reset);
            }
            ui.separator();
            let before = (self.speed_max, self.steps_per_frame);
            ui.checkbox(&mut self.speed_max, "flat out");
            ui.add_enabled(
                !self.speed_max,
                egui::DragValue::new(&mut self.steps_per_frame)
                    .range(1..=100_000)
                    .suffix(" steps/frame"),
            );
            if before != (self.speed_max, self.steps_per_frame) {
                self.live.send(Command::SetSpeed(if self.speed_max {
                    Speed::Max
                } else {
                    Speed::StepsPerFrame(self.steps_per_frame)
                }));
            }
            ui.separator();
            let layers = self.style.layers;
            let l = &mut self.style.layers;
            ui.checkbox(&mut l.particles, "particles");
            ui.checkbox(&mut l.bonds, "bonds");
            for kind in CrackKind::ALL {
                let (k, name) = (kind.index(), kind.label());
                let [r, g, b] = palette::crack_rgb(kind);
                ui.checkbox(
                    &mut l.cracks[k],
                    egui::RichText::new(name).color(egui::Color32::from_rgb(r, g, b)),
                );
            }
            ui.checkbox(&mut l.joints, "joints");
            ui.checkbox(&mut l.walls, "walls");
            if layers != self.style.layers {
                self.geometry_dirty = true;
            }
            ui.separator();
            let field = self.style.field;
            egui::ComboBox::from_id_salt("field")
                .selected_text(format!("colour: {}", field.name()))
                .show_ui(ui, |ui| {
                    for f in Field::ALL {
                        ui.selectable_value(&mut self.style.field, f, f.name());
                    }
                });
            if field != self.style.field {
                self.style.colormap = ColorMap::for_field(self.style.field);
                self.geometry_dirty = true;
            }
            let map = self.style.colormap;
            egui::ComboBox::from_id_salt("colormap")
                .selected_text(map.name())
                .show_ui(ui, |ui| {
                    for m in ColorMap::ALL {
                        ui.selectable_value(&mut self.style.colormap, m, m.name());
                    }
                });
            if map != self.style.colormap {
                self.geometry_dirty = true;
            }
            if ui
                .button("fit")
                .on_hover_text("fit the specimen (or double-click it)")
                .clicked()
            {
                self.view = None;
            }
            ui.separator();
            ui.add(egui::TextEdit::singleline(&mut self.export_path).desired_width(140.0));
            if ui
                .add_enabled(self.snap.is_some(), egui::Button::new("export PNG"))
                .clicked()
            {
                self.export_message = Some(self.export());
            }
            ui.separator();
            ui.add(
                egui::DragValue::new(&mut self.max_fps)
                    .range(0.5..=120.0)
                    .suffix(" fps max"),
            )
            .on_hover_text(
                "redraws per second while the solver runs; on a software rasteriser every frame \
                 takes CPU from the solver",
            );
            ui.toggle_value(&mut self.show_inspector, "fracture inspector");
        });
        if let Some(m) = &self.export_message {
            ui.label(m);
        }
    }

    /// Writes the current view, as drawn, to the export path.
    fn export(&mut self) -> String {
        let (Some(snap), Some(view)) = (&self.snap, self.view) else {
            return "nothing to export yet".into();
        };
        if self.exporter.is_none() {
            match Offscreen::new() {
                Ok(r) => self.exporter = Some(r),
                Err(e) => return format!("export failed: {e}"),
            }
        }
        let r = self.exporter.as_mut().expect("set above");
        let aspect = self.last_viewport.1 / self.last_viewport.0.max(1.0);
        let size = (1600.0, 1600.0 * aspect);
        let zoom = size.0 / self.last_viewport.0.max(1.0);
        let camera = View {
            centre: view.centre,
            points_per_m: view.points_per_m * zoom,
        }
        .camera(size, 1.0);
        let style = Style {
            long_side_px: camera.width.max(camera.height),
            title: Some(self.scene.name.clone()),
            ..self.style.clone()
        };
        let path = PathBuf::from(&self.export_path);
        match r
            .picture(snap, &style, &camera)
            .map_err(crate::app::render::frames::PictureError::from)
            .and_then(|p| crate::app::render::frames::write_png(&path, &p))
        {
            Ok(()) => format!("wrote {}", path.display()),
            Err(e) => format!("export failed: {e:#}"),
        }
    }
}

impl App {
    fn run_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Run");
        let current = self
            .picked
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "(built-in default)".into());
        let mut chosen = None;
        egui::ComboBox::from_id_salt("scene")
            .selected_text(current)
            .width(240.0)
            .show_ui(ui, |ui| {
                for f in &self.scene_files {
                    if ui
                        .selectable_label(self.picked.as_ref() == Some(f), f.display().to_string())
                        .clicked()
                    {
                        chosen = Some(f.clone());
                    }
                }
            });
        if let Some(f) = chosen {
            match load(&f) {
                Ok(s) => {
                    self.input_error = None;
                    self.picked = Some(f);
                    self.load_scene(s);
                }
                Err(e) => self.input_error = Some(format!("{e:#}")),
            }
        }
        ui.label(format!(
            "{} — {:?} test",
            self.scene.name, self.scene.loading.test
        ));
        egui::Grid::new("params").num_columns(3).show(ui, |ui| {
            let p = &mut self.params;
            for (label, value, unit) in [
                ("seed", &mut p.seed, ""),
                ("width", &mut p.width_mm, "mm"),
                ("height", &mut p.height_mm, "mm"),
                ("Rmin", &mut p.r_min_mm, "mm"),
                ("platen velocity", &mut p.platen_velocity_m_s, "m/s"),
                ("local damping", &mut p.damping, ""),
                ("stop at axial strain", &mut p.max_axial_strain_pct, "%"),
            ] {
                ui.label(label);
                ui.add(egui::TextEdit::singleline(value).desired_width(80.0));
                ui.label(unit);
                ui.end_row();
            }
        });
        if ui
            .button("Build with these values")
            .on_hover_text("validated as a scene file is; a bad value is named and nothing starts")
            .clicked()
        {
            match self.params.apply(&self.scene) {
                Ok(s) => {
                    self.input_error = None;
                    self.load_scene(s);
                }
                Err(e) => self.input_error = Some(e),
            }
        }
        if let Some(e) = &self.input_error {
            ui.colored_label(egui::Color32::from_rgb(200, 40, 40), e);
        }
        ui.separator();
        ui.label("Change while running:");
        let v = self.velocity;
        ui.add(
            egui::Slider::new(&mut self.velocity, 0.005..=1.0)
                .logarithmic(true)
                .text("platen m/s"),
        );
        if v != self.velocity {
            self.live.send(Command::SetPlatenVelocity(self.velocity));
        }
        let d = self.damping;
        ui.add(egui::Slider::new(&mut self.damping, 0.0..=0.95).text("damping α"));
        if d != self.damping {
            self.live.send(Command::SetDamping(self.damping));
        }
        ui.separator();
        ui.heading("Progress");
        ui.label(&self.status);
        if let Some(s) = &self.snap {
            ui.label(format!(
                "step {}   strain {:.3} %   stress {:.1} MPa",
                s.step,
                100.0 * s.strain_axial,
                s.stress_axial / MPA
            ));
        }
        ui.label(format!(
            "{} particles, {} bonds   {:.2} µs/step ({:.2e} particle-steps/s)",
            self.particles,
            self.bonds,
            self.seconds_per_step * 1e6,
            if self.seconds_per_step > 0.0 {
                self.particles as f64 / self.seconds_per_step
            } else {
                0.0
            }
        ));
        let n = self.curves.totals();
        ui.label(format!(
            "cracks: {} tensile, {} shear, {} joint tensile, {} joint shear",
            n[0], n[1], n[2], n[3]
        ));
        ui.separator();
        ui.heading("Quasi-static checks");
        let loading = &self.scene.loading;
        // As the engine checks them: over the rows before the peak, once the stress is above a
        // fifth of it (as `measurement` does); after the peak the lights keep the pre-peak worst.
        let rows = &self.curves.rows;
        let peak_at = rows
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.stress.total_cmp(&b.1.stress))
            .map_or(0, |(k, _)| k);
        let (imbalance, energy) = crate::lab_test::measurement::quasi_static_checks(rows);
        let after = peak_at + 1 < rows.len();
        let when = if after {
            "worst before the peak"
        } else {
            "worst so far"
        };
        indicator(
            ui,
            light(imbalance, loading.platen_balance_tolerance),
            &format!(
                "platen balance {:.1} % ({when}; tolerance {:.0} %)",
                100.0 * imbalance,
                100.0 * loading.platen_balance_tolerance
            ),
        );
        indicator(
            ui,
            light(energy, loading.energy_ratio_tolerance),
            &format!(
                "kinetic/strain energy {:.1e} ({when}; tolerance {:.0e})",
                energy, loading.energy_ratio_tolerance
            ),
        );
        if let Some(r) = &self.results {
            ui.separator();
            ui.heading("Result");
            ui.label(format!(
                "UCS {:.1} MPa   E {:.2} GPa   ν {:.3}",
                r.peak_stress / MPA,
                r.young_tangent / 1e9,
                r.poisson
            ));
            ui.label(format!(
                "CIS {}   CDS {}",
                r.cis
                    .map(|v| format!("{:.1} MPa", v / MPA))
                    .unwrap_or("-".into()),
                r.cds
                    .map(|v| format!("{:.1} MPa", v / MPA))
                    .unwrap_or("-".into())
            ));
        }
        for m in self.messages.iter().rev().take(5) {
            ui.colored_label(egui::Color32::from_rgb(200, 120, 0), m);
        }
    }

    fn plots(&mut self, ui: &mut egui::Ui) {
        let h = (ui.available_height() / 3.0 - 24.0).max(120.0);
        let rows = &self.curves.rows;
        ui.label("axial stress (MPa) against axial and lateral strain (%)");
        let axial: Vec<[f64; 2]> = rows
            .iter()
            .map(|r| [100.0 * r.strain_axial, r.stress / MPA])
            .collect();
        let lateral: Vec<[f64; 2]> = rows
            .iter()
            .map(|r| [100.0 * r.strain_lateral, r.stress / MPA])
            .collect();
        let now = axial.last().copied();
        Plot::new("stress-strain")
            .height(h)
            .legend(Legend::default())
            .show(ui, |p| {
                p.line(Line::new("axial", PlotPoints::from(axial)));
                p.line(Line::new("lateral", PlotPoints::from(lateral)));
                if let Some(pt) = now {
                    p.points(Points::new("now", vec![pt]).radius(4.0));
                }
            });
        let bin_mpa = crate::lab_test::ae::STRESS_BIN / MPA;
        ui.label(format!(
            "AE events before the peak per {bin_mpa} MPa of axial stress"
        ));
        let bars: Vec<Bar> = self
            .curves
            .ae_per_stress()
            .into_iter()
            .map(|(lo, n)| Bar::new(lo / MPA + 0.5 * bin_mpa, n as f64).width(0.9 * bin_mpa))
            .collect();
        let stress_now = self.snap.as_ref().map(|s| s.stress_axial / MPA);
        Plot::new("ae").height(h).show(ui, |p| {
            p.bar_chart(BarChart::new("AE", bars));
            if let Some(s) = stress_now {
                p.vline(egui_plot::VLine::new("now", s));
            }
        });
        ui.label("cracks by kind against step");
        let counts = &self.curves.crack_counts;
        Plot::new("cracks")
            .height(h)
            .legend(Legend::default())
            .show(ui, |p| {
                for kind in CrackKind::ALL {
                    let (k, name) = (kind.index(), kind.label());
                    let pts: Vec<[f64; 2]> = counts
                        .iter()
                        .map(|(s, n)| [*s as f64, n[k] as f64])
                        .collect();
                    if pts.iter().any(|p| p[1] > 0.0) {
                        let [r, g, b] = palette::crack_rgb(kind);
                        p.line(
                            Line::new(name, PlotPoints::from(pts))
                                .color(egui::Color32::from_rgb(r, g, b)),
                        );
                    }
                }
            });
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let size = (rect.width() as f64, rect.height() as f64);
        self.last_viewport = size;
        ui.painter()
            .rect_filled(rect, 0.0, egui::Color32::from_rgb(255, 255, 255));
        let Some(snap) = &self.snap else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                &self.status,
                egui::FontId::proportional(18.0),
                egui::Color32::DARK_GRAY,
            );
            return;
        };
        let view = self.view.get_or_insert_with(|| View::fit(snap, size));
        let rel = |p: egui::Pos2| {
            (
                (p.x - rect.center().x) as f64,
                (p.y - rect.center().y) as f64,
            )
        };
        if response.dragged() {
            let d = response.drag_delta();
            view.pan((d.x as f64, d.y as f64));
        }
        if response.double_clicked() {
            *view = View::fit(snap, size);
        }
        if let Some(pos) = response.hover_pos() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y) as f64;
            if scroll != 0.0 {
                view.zoom((scroll * 0.003).exp(), rel(pos));
            }
        }
        let ppp = ui.ctx().pixels_per_point() as f64;
        let camera = view.camera(size, ppp);
        if self.geometry_dirty {
            self.style.long_side_px = camera.width.max(camera.height);
            self.geometry = Arc::new(Geometry::build(snap, &self.style));
            self.geometry_dirty = false;
        }
        if self.can_draw {
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                rect,
                ViewportPaint {
                    geometry: self.geometry.clone(),
                    camera,
                    outline_px: if self.style.outlines { ppp as f32 } else { 0.0 },
                },
            ));
        }
        // What is under the pointer.
        if let Some(pos) = response.hover_pos() {
            let world = view.world(rel(pos));
            let reach = 6.0 / view.points_per_m;
            let text = if let Some(k) = pick_crack(snap, world, reach) {
                let c = &snap.cracks[k];
                Some(format!(
                    "crack {k}: {:?}\nbroke at step {}\naxial stress then {:.1} MPa\nat ({:.2}, {:.2}) mm",
                    c.kind,
                    c.step,
                    c.stress as f64 / MPA,
                    c.centre[0] * 1e3,
                    c.centre[1] * 1e3
                ))
            } else {
                pick_particle(snap, world).map(|i| {
                    format!(
                        "particle {i}\nradius {:.3} mm\nat ({:.2}, {:.2}) mm\ndisplacement {:.4} mm\nmean stress {:.1} MPa\nbroken bonds {}",
                        snap.radius[i] * 1e3,
                        snap.pos[i][0] * 1e3,
                        snap.pos[i][1] * 1e3,
                        snap.displacement[i] * 1e3,
                        snap.mean_stress[i] as f64 / MPA,
                        snap.broken_bonds[i]
                    )
                })
            };
            if let Some(t) = text {
                let font = egui::FontId::monospace(12.0);
                let galley =
                    ui.painter()
                        .layout_no_wrap(t, font, egui::Color32::from_rgb(20, 20, 20));
                let at = pos + egui::vec2(14.0, 14.0);
                let bg = egui::Rect::from_min_size(at, galley.size()).expand(4.0);
                ui.painter().rect_filled(
                    bg,
                    3.0,
                    egui::Color32::from_rgba_unmultiplied(255, 255, 230, 235),
                );
                ui.painter().galley(at, galley, egui::Color32::BLACK);
            }
        }
        // Scale bar, as in the offscreen pictures.
        let (len, label) =
            crate::app::render::overlay::scale_bar_length(0.25 * size.0 / view.points_per_m);
        let px = (len * view.points_per_m) as f32;
        let y = rect.bottom() - 18.0;
        let x = rect.left() + 14.0;
        let ink = egui::Stroke::new(3.0, egui::Color32::from_rgb(30, 30, 30));
        ui.painter()
            .line_segment([egui::pos2(x, y), egui::pos2(x + px, y)], ink);
        ui.painter().text(
            egui::pos2(x + px + 8.0, y),
            egui::Align2::LEFT_CENTER,
            label,
            egui::FontId::proportional(13.0),
            egui::Color32::from_rgb(30, 30, 30),
        );
        if let Some((lo, hi)) = self.geometry.range {
            let f = self.style.field;
            ui.painter().text(
                egui::pos2(rect.right() - 10.0, y),
                egui::Align2::RIGHT_CENTER,
                format!(
                    "{} {}: {:.3} … {:.3} ({})",
                    f.name(),
                    f.unit(),
                    lo * f.scale(),
                    hi * f.scale(),
                    self.style.colormap.name()
                ),
                egui::FontId::proportional(13.0),
                egui::Color32::from_rgb(30, 30, 30),
            );
        }
    }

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
                self.live.send(Command::Pause);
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

fn indicator(ui: &mut egui::Ui, l: Light, text: &str) {
    let colour = match l {
        Light::Green => egui::Color32::from_rgb(40, 160, 60),
        Light::Amber => egui::Color32::from_rgb(230, 150, 0),
        Light::Red => egui::Color32::from_rgb(210, 40, 40),
    };
    ui.horizontal(|ui| {
        let (r, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
        ui.painter().circle_filled(r.center(), 6.0, colour);
        ui.label(text);
    });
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
