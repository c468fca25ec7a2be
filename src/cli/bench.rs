//! `rockdem bench`: the solver's, the renderer's and the live thread's speed.

use anyhow::Result;
#[cfg(feature = "render")]
use rockdem::app::render::{ColorMap, Layers, Offscreen, Style};
#[cfg(feature = "render")]
use rockdem::lab_test::snapshot::Field;
use rockdem::scene::Scene;
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct BenchCommand {
    /// Approximate particle count of the specimen (2:1 tall, Heishan material).
    #[arg(long, default_value_t = 20_000)]
    pub particles: usize,
    /// Timed steps (after genesis and a short start-up of loading).
    #[arg(long, default_value_t = 3000)]
    pub steps: u64,
    /// Time this many blocks of --steps steps one after the other and report each block's
    /// speed with their median and best (on a shared or noisy machine the median is the figure
    /// to compare; the pass shares are of all blocks together).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub repeat: u64,
    /// Add layered bonded smooth joints at this spacing (m) to time joint contacts too,
    /// e.g. 0.0005 makes a third of the contacts joint contacts.
    #[arg(long)]
    pub joint_spacing: Option<f64>,
    /// A flat-jointed material (`material.flat_joint` at its defaults) instead of contact
    /// bonds, to time flat-jointed interfaces against contact bonds.
    #[arg(long)]
    pub flat_joint: bool,
    /// Time the renderer instead: frames of a synthetic bonded packing of --particles disks
    /// with 5 % of its bonds broken, at --size pixels, on the machine's adapter.
    #[arg(long)]
    pub render: bool,
    /// Picture size for --render, pixels on the long side.
    #[arg(long, default_value_t = 1024)]
    pub size: u32,
    /// Frames timed with --render.
    #[arg(long, default_value_t = 20)]
    pub frames: usize,
    /// Time the live run the GUI attaches to instead: play for this many seconds with a
    /// reader taking 4 snapshots a second (as the GUI on a software rasteriser), no drawing.
    #[arg(long, value_name = "S")]
    pub live_s: Option<f64>,
}

impl BenchCommand {
    pub fn run(&self) -> Result<()> {
        if let Some(s) = self.live_s {
            cmd_bench_live(self.particles, s)
        } else if self.render {
            #[cfg(feature = "render")]
            return cmd_bench_render(self.particles, self.size, self.frames);
            #[cfg(not(feature = "render"))]
            anyhow::bail!(super::pictures::NO_RENDER)
        } else {
            cmd_bench(
                self.particles,
                self.steps,
                self.repeat,
                self.joint_spacing,
                self.flat_joint,
            )
        }
    }
}

/// A synthetic bonded packing of about `n` disks for timing the renderer: a jittered triangular
/// lattice 1:2 tall with Heishan's radius spread, three bonds per disk, 5 % of them broken.
#[cfg(feature = "render")]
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

#[cfg(feature = "render")]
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
    use rockdem::app::live::{Event, LiveRun, Request};
    let scene = bench_scene(particles, None, false)?;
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
    run.send(Request::Play);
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
fn bench_scene(particles: usize, joint_spacing: Option<f64>, flat_joint: bool) -> Result<Scene> {
    let mut scene = Scene::from_ron_str("Scene(version: 1, name: \"bench\")", "bench")?;
    // Width:height 1:2: the area that holds `particles` disks at the scene's Rmin and porosity.
    let sp = &scene.specimen;
    let area = particles as f64 * sp.mean_disk_area_over_r_min_squared() * sp.r_min_m.powi(2)
        / (1.0 - sp.porosity);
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
    if flat_joint {
        scene.material.flat_joint = Some(Default::default());
    }
    Ok(scene)
}

fn cmd_bench(
    particles: usize,
    block_steps: u64,
    repeat: u64,
    joint_spacing: Option<f64>,
    flat_joint: bool,
) -> Result<()> {
    let scene = bench_scene(particles, joint_spacing, flat_joint)?;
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
    let mut blocks = Vec::new();
    for _ in 0..repeat {
        let t0 = Instant::now();
        for _ in 0..block_steps {
            solver.step(model);
        }
        blocks.push(t0.elapsed().as_secs_f64());
    }
    let s: f64 = blocks.iter().sum();
    let steps = block_steps * repeat;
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
    let flat_s = t.flat - times0.flat;
    let plain_s = t.contacts - times0.contacts - joint_s - flat_s;
    let flat = model.flat_joints.len();
    let flat_active = model.flat_joints.iter().filter(|c| c.is_active()).count();
    println!(
        "bench: {n} particles, {bonds0} intact bonds, {plain} grain + {joints} joint contacts in the lists, {steps} steps in {s:.3} s on {} threads\n  {:.3e} particle-steps/s, {:.3e} contact-steps/s; {} neighbour rebuilds\n  time per step: grain contacts {:.0} %, joint contacts {:.0} %, particles {:.0} %, rebuilds {:.0} %\n  wall-clock ns per contact-step (all candidates): grain {}, joint {}; per active (touching or bonded) contact: grain {} ({plain_active}), joint {} ({joint_active})\n  flat-jointed interfaces: {flat} in the list, {flat_active} active, {:.0} % of the step, ns per interface-step {}, per active {}",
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
        100.0 * flat_s / s,
        per(flat_s, flat),
        per(flat_s, flat_active),
    );
    if repeat > 1 {
        let rate = |secs: f64| n as f64 * block_steps as f64 / secs;
        let each: Vec<String> = blocks.iter().map(|&b| format!("{:.3e}", rate(b))).collect();
        let mut sorted = blocks.clone();
        sorted.sort_by(f64::total_cmp);
        println!(
            "  {repeat} blocks of {block_steps} steps, particle-steps/s: median {:.3e}, best {:.3e} (each: {})",
            rate(sorted[sorted.len() / 2]),
            rate(sorted[0]),
            each.join(", ")
        );
    }
    Ok(())
}
