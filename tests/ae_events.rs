//! AE events against hand-computed sources: chains of bonded disks whose middle bond breaks.
//!
//! A straight chain 0–1–2–3 of equal disks (radius r) is stretched by a spacing δ over touching, so
//! every bond carries the tension T = kn·δ and every particle is in equilibrium; the ends are held
//! (no inverse mass). The middle bond is weaker than T and breaks at the first step. Its source is
//! particles 1 and 2; the contacts to the rest are 0–1 and 2–3, each at lever arm s = 2r + δ from
//! the crack (the contact points are the midpoints). Before, particle 1 pulled particle 0 towards
//! +x with T; at rest after the break it pulls with nothing, so ΔF = −T·x̂ at arm −s·x̂, and
//! symmetrically on the other side: M_xx = 2·T·s, every other component 0. That is a linear
//! dipole along the bond: m1 = 2Ts, m2 = 0, Feignier–Young ratio +50 % (tensile), axis at 0°.
//!
//! The event keeps the tensor of its largest scalar moment. Particles 1 and 2 each swing on the
//! spring left to them; under PFC local damping α a swing from rest overshoots the equilibrium by
//! √((1−α)/(1+α)) of its amplitude (work (1−α)·kA²/2 gained towards it, (1+α)·kB²/2 spent past it),
//! so the peak lies between the static 2Ts and 2Ts·(1 + √((1−α)/(1+α))).

use glam::DVec2;
use rockdem::dem::bonds::ContactBond;
use rockdem::dem::contacts::LinearLaw;
use rockdem::dem::model::Model;
use rockdem::dem::particles::Particles;
use rockdem::dem::solver::Solver;
use rockdem::dem::timestep::TimeStep;
use rockdem::lab_test::ae_events::{AeEvent, EventTracker};
use rockdem::lab_test::moment_tensor::SourceType;
use rockdem::scene::AeEvents;

const R: f64 = 0.01;
const KN: f64 = 1.0e8;
const DAMPING: f64 = 0.7;
const DT: f64 = 1e-6;

/// Chains of four disks, one per entry of `chains`: (start point, spacing stretch δ, strength of
/// the middle bond, speed at which the chain's ends are pulled apart, m/s). Every other bond is
/// unbreakable.
fn chains(chains: &[(DVec2, f64, f64, f64)]) -> (Model, Vec<f64>) {
    let law = LinearLaw {
        kn: KN,
        ks: KN / 2.0,
        friction: 0.5,
        rolling: 0.0,
    };
    let mut p = Particles::new(1.0, 2700.0);
    for &(start, _, _, _) in chains {
        for k in 0..4 {
            p.push(start + DVec2::new(2.0 * R * k as f64, 0.0), R);
        }
    }
    let mut m = Model::new(p, law, DAMPING);
    Solver::new(0.2 * R, TimeStep::Fixed(DT)).prepare(&mut m);
    let strengths: Vec<f64> = chains.iter().map(|c| c.2).collect();
    m.bond_touching_pairs(|i, j| {
        let middle = i % 4 == 1 && j == i + 1;
        ContactBond {
            normal_strength_n: if middle { strengths[i / 4] } else { 1e12 },
            shear_strength_n: 1e12,
        }
    });
    for (c, &(start, delta, _, speed)) in chains.iter().enumerate() {
        for k in 0..4 {
            let b = &mut m.particles.body[4 * c + k];
            b.pos = start + DVec2::new((2.0 * R + delta) * k as f64, 0.0);
        }
        for (k, v) in [(0, -speed), (3, speed)] {
            let i = 4 * c + k;
            m.particles.inv_mass[i] = 0.0;
            m.particles.inv_inertia[i] = 0.0;
            m.particles.body[i].vel = DVec2::new(v, 0.0);
        }
    }
    let tensions = chains.iter().map(|c| KN * c.1).collect();
    (m, tensions)
}

/// Steps the model `steps` times with a tracker of the default rule, or of `rule`.
fn run(mut m: Model, steps: usize, rule: AeEvents) -> (Vec<AeEvent>, EventTracker, Vec<u64>) {
    let mut s = Solver::new(0.2 * R, TimeStep::Fixed(DT));
    s.prepare(&mut m);
    let mut tracker = EventTracker::new(&m, &rule);
    let mut break_steps = Vec::new();
    for step in 1..=steps as u64 {
        s.step(&mut m);
        break_steps.extend(s.breaks().iter().map(|_| step));
        tracker.observe(&s, &m, step, m.time, 0.0);
    }
    (tracker.events(), tracker, break_steps)
}

/// A long window: the event stays open while the source rings down.
fn ringing() -> AeEvents {
    AeEvents {
        rupture_speed_fraction: 1e-4,
        ..AeEvents::default()
    }
}

#[test]
fn a_bond_broken_in_tension_is_a_linear_dipole_along_it() {
    let delta = 2e-5;
    let (m, t) = chains(&[(DVec2::ZERO, delta, 1000.0, 0.0)]);
    let (events, _, breaks) = run(m, 40_000, ringing());
    assert_eq!(breaks, vec![1], "the middle bond breaks at the first step");
    assert_eq!(events.len(), 1);
    let e = events[0];
    assert_eq!(e.cracks(), 1);
    assert_eq!(e.source_particles, 2);
    let (m1, m2, axis) = e.tensor.principal();
    let statics = 2.0 * t[0] * (2.0 * R + delta);
    let overshoot = ((1.0 - DAMPING) / (1.0 + DAMPING)).sqrt();
    assert!(
        m1 >= statics * (1.0 - 1e-3) && m1 <= statics * (1.0 + overshoot) * (1.0 + 1e-3),
        "m1 {m1:e}, static {statics:e}, bound x{:.3}",
        1.0 + overshoot
    );
    // Along the chain only: the other components vanish to round-off of the forces.
    assert!(m2.abs() < 1e-9 * m1, "m2 {m2:e}");
    assert!(axis.min(180.0 - axis) < 1e-6, "axis {axis}°");
    assert!((e.tensor.isotropic_ratio() - 50.0).abs() < 1e-6);
    assert_eq!(e.source_type(), SourceType::Tensile);
    // The bond's strain energy, T²/(2kn): what the energy magnitude reads.
    let energy = t[0] * t[0] / (2.0 * KN);
    assert!(
        (e.energy / energy - 1.0).abs() < 1e-12,
        "{} vs {energy}",
        e.energy
    );
}

/// The whole ring-down settles where the static count puts it: with the window long, the tensor
/// passes the static value (the peak is at or above it, the first check), and the source at rest
/// is in force and moment balance, so the summed tensor is symmetric.
#[test]
fn the_tensor_of_a_source_at_rest_is_symmetric() {
    let (m, _) = chains(&[(DVec2::ZERO, 2e-5, 1000.0, 0.0)]);
    let (events, _, _) = run(m, 200_000, ringing());
    assert!(events[0].tensor.asymmetry() < 1e-9);
}

/// The join distance is two mean diameters (4r); the window is the time a rupture at half the
/// shear-wave speed takes to cross it.
#[test]
fn breaks_close_in_space_and_time_are_one_event() {
    let delta = 2e-5;
    let near = DVec2::new(0.0, 2.4 * R);
    let (m, _) = chains(&[
        (DVec2::ZERO, delta, 1000.0, 0.0),
        (near, delta, 1000.0, 0.0),
    ]);
    let (events, tracker, breaks) = run(m, 2000, AeEvents::default());
    assert_eq!(breaks, vec![1, 1]);
    let (join, _) = tracker.rule();
    assert!((join - 4.0 * R).abs() < 1e-12);
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0].cracks(), 2);
    assert_eq!(events[0].source_particles, 4);
}

#[test]
fn breaks_far_apart_in_space_are_two_events() {
    let delta = 2e-5;
    let far = DVec2::new(0.0, 2.4 * R + 4.0 * R);
    let (m, _) = chains(&[(DVec2::ZERO, delta, 1000.0, 0.0), (far, delta, 1000.0, 0.0)]);
    let (events, _, breaks) = run(m, 2000, AeEvents::default());
    assert_eq!(breaks, vec![1, 1]);
    assert_eq!(events.len(), 2);
    assert!(events.iter().all(|e| e.cracks() == 1));
}

/// The second chain is stretched to half its bond's strength and pulled apart, so its bond
/// breaks later than the first chain's window: two events, though 2.4r apart. The same second
/// chain breaking inside the window (pulled fast) joins the first.
#[test]
fn breaks_far_apart_in_time_are_two_events() {
    let delta = 2e-5;
    let near = DVec2::new(0.0, 2.4 * R);
    let pulled = |speed: f64| {
        let (m, _) = chains(&[
            (DVec2::ZERO, delta, 1000.0, 0.0),
            (near, 0.5 * delta, KN * delta, speed),
        ]);
        m
    };
    let (_, tracker, _) = run(pulled(0.0), 1, AeEvents::default());
    let window_steps = tracker.rule().1 / DT;
    // Slowly: the tension half way to the strength needs δ/2 more stretch on each of three bonds.
    let (events, _, breaks) = run(pulled(0.005), 20_000, AeEvents::default());
    assert_eq!(breaks.len(), 2);
    assert!(
        (breaks[1] - breaks[0]) as f64 > 2.0 * window_steps,
        "{breaks:?}, window {window_steps} steps"
    );
    assert_eq!(events.len(), 2);
    let (events, _, breaks) = run(pulled(0.1), 20_000, AeEvents::default());
    assert_eq!(breaks.len(), 2);
    assert!(
        ((breaks[1] - breaks[0]) as f64) < window_steps,
        "{breaks:?}"
    );
    assert_eq!(events.len(), 1);
}

/// In a real specimen (a 20 × 40 mm Heishan UCS test, ~1,500 particles: the 10 × 20 mm test
/// has too few shear breaks, about 5, for a mean), every event of one crack reads as its crack: a bond broken in tension pushes its two grains apart along the bond — close to the
/// chain's linear dipole, R = +50 % — and a bond broken in shear slides them past each other, a
/// double couple, R = 0. The means over the specimen's single-crack events are held to the
/// midpoints between those and the Feignier–Young threshold of 30 % (a neighbourhood adds or
/// takes a little volume from each source, so single events scatter about the ideal).
#[test]
fn single_tensile_breaks_read_tensile_and_single_shear_breaks_read_double_couple() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/small_ucs.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut scene = rockdem::scene::Scene::from_ron_str(&text, "small_ucs.ron").unwrap();
    scene.specimen.width_m = 0.02;
    scene.specimen.height_m = 0.04;
    let out = rockdem::lab_test::job::run(&scene, &mut rockdem::lab_test::job::Silent).unwrap();
    let mean_ratio = |kind: usize| {
        let r: Vec<f64> = out
            .record
            .events
            .iter()
            .filter(|e| e.cracks() == 1 && e.kinds[kind] == 1 && e.m0() > 0.0)
            .map(|e| e.tensor.isotropic_ratio())
            .collect();
        (r.iter().sum::<f64>() / r.len().max(1) as f64, r.len())
    };
    let (tensile, n_t) = mean_ratio(rockdem::dem::bonds::CrackKind::Tensile.index());
    let (shear, n_s) = mean_ratio(rockdem::dem::bonds::CrackKind::Shear.index());
    assert!(
        n_t >= 20 && n_s >= 20,
        "{n_t} tensile, {n_s} shear single-crack events"
    );
    assert!(tensile > 40.0, "tensile breaks: mean R {tensile:.1} %");
    assert!(shear.abs() < 15.0, "shear breaks: mean R {shear:.1} %");
    let cracks = out.record.cracks.len();
    let in_events: usize = out.record.events.iter().map(|e| e.cracks()).sum();
    assert_eq!(in_events, cracks, "every crack is in one event");
}
