//! The smooth-joint contact model against exact two-particle cases, through the full solver.

use glam::DVec2;
use rockdem::dem::bonds::CrackKind;
use rockdem::dem::contacts::LinearLaw;
use rockdem::dem::joints::{Joint, JointLaw, JointReading};
use rockdem::dem::model::Model;
use rockdem::dem::particles::Particles;
use rockdem::dem::solver::Solver;
use rockdem::dem::timestep::TimeStep;

const R: f64 = 0.01;
const KN_AREA: f64 = 1.0e11; // Pa/m
const DT: f64 = 1e-6;

fn law(friction: f64) -> JointLaw {
    JointLaw {
        kn: KN_AREA,
        ks: KN_AREA,
        friction,
        tan_dilation: 0.0,
        tensile_strength: 1e12,
        cohesion: 1e12,
        tan_bond_friction: 0.0,
        reading: JointReading::Smooth,
    }
}

/// Two heavy disks whose centre line crosses a joint through the origin at `angle`.
fn pair_across(angle: f64, p0: DVec2, p1: DVec2, jl: JointLaw) -> (Model, Solver) {
    let mut p = Particles::new(1.0, 1e15);
    p.push(p0, R);
    p.push(p1, R);
    let mut m = Model::new(
        p,
        LinearLaw {
            kn: 1e9,
            ks: 1e9,
            friction: 0.3,
            rolling: 0.0,
        },
        0.0,
    );
    let d = DVec2::new(angle.cos(), angle.sin());
    m.joints = vec![Joint {
        a: -d,
        b: d,
        set: 0,
    }];
    m.joint_law = Some(jl);
    let mut s = Solver::new(0.005, TimeStep::Fixed(DT));
    s.prepare(&mut m);
    assert_eq!(
        m.joint_contacts.len(),
        1,
        "the pair must be a joint contact"
    );
    assert!(m.contacts.is_empty());
    (m, s)
}

fn drive(m: &mut Model, s: &mut Solver, v1: DVec2, steps: usize) {
    for _ in 0..steps {
        for b in &mut m.particles.body {
            b.vel = DVec2::ZERO;
            b.spin = 0.0;
        }
        m.particles.body[1].vel = v1;
        s.step(m);
    }
}

/// Across a horizontal joint, with the centre line 18° off vertical (an ordinary contact would
/// push the upper disk up as it rides over), sliding along the joint keeps the normal force
/// exactly and holds the shear force at μ·Fn.
#[test]
fn sliding_along_a_horizontal_joint_holds_mu_fn_with_no_push_off() {
    let p1 = DVec2::new(0.006, 0.009);
    let (mut m, mut s) = pair_across(0.0, DVec2::new(0.0, -0.009), p1, law(0.5));
    // Start in compression: close the joint by 1e-6 m along its normal.
    drive(&mut m, &mut s, DVec2::new(0.0, -1.0), 1);
    let fn0 = m.joint_contacts[0].normal_force;
    assert!(fn0 > 0.0);
    // 2 mm of sliding: the trial shear force ks·A·δ = 4e6 N is far past μ·Fn ≈ 5e5 N.
    drive(&mut m, &mut s, DVec2::new(-1.0, 0.0), 2000);
    let c = m.joint_contacts[0];
    assert!(
        (c.normal_force / fn0 - 1.0).abs() < 1e-12,
        "Fn {fn0} -> {}",
        c.normal_force
    );
    assert!(
        (c.shear_force.abs() / (0.5 * fn0) - 1.0).abs() < 1e-12,
        "Fs {}",
        c.shear_force
    );

    // The same motion on an ordinary contact changes the normal force: the test can tell.
    let mut p = Particles::new(1.0, 1e15);
    p.push(DVec2::new(0.0, -0.009), R);
    p.push(p1, R);
    let mut plain = Model::new(
        p,
        LinearLaw {
            kn: 1e9,
            ks: 1e9,
            friction: 0.5,
            rolling: 0.0,
        },
        0.0,
    );
    let mut s2 = Solver::new(0.005, TimeStep::Fixed(DT));
    s2.prepare(&mut plain);
    let (_, before, _) = plain.contact_forces(0).unwrap();
    drive(&mut plain, &mut s2, DVec2::new(-1.0, 0.0), 2000);
    let (_, after, _) = plain.contact_forces(0).unwrap();
    assert!(
        (after - before).abs() > 0.1 * before,
        "ordinary contact: {before} -> {after}"
    );
}

/// Across a joint inclined at 30°, pressing the upper disk straight down resolves the motion on
/// the joint: ΔFn = kn·A·(−v·n)·t and ΔFs = −ks·A·(v·t)·t, and the force on the disk is
/// Fn·n + Fs·t, not along the centre line.
#[test]
fn an_inclined_joint_resolves_forces_on_its_normal() {
    let angle = 30f64.to_radians();
    let jl = law(10.0); // no slip in this test
    let (mut m, mut s) = pair_across(angle, DVec2::new(0.0, -0.0099), DVec2::new(0.0, 0.0099), jl);
    let start = m.joint_contacts[0];
    let n = start.normal;
    let t = DVec2::new(-n.y, n.x);
    let v = DVec2::new(0.0, -1e-3);
    let steps = 1000;
    drive(&mut m, &mut s, v, steps);
    let c = m.joint_contacts[0];
    let dt_total = steps as f64 * DT;
    let a = c.area;
    assert!((a - 2.0 * R).abs() < 1e-15);
    let dfn = KN_AREA * a * (-v.dot(n)) * dt_total;
    let dfs = -KN_AREA * a * v.dot(t) * dt_total;
    assert!(((c.normal_force - start.normal_force) / dfn - 1.0).abs() < 1e-9);
    assert!((c.shear_force / dfs - 1.0).abs() < 1e-9);
    assert!((n - DVec2::new(-angle.sin(), angle.cos())).length() < 1e-12);
}

fn bonded_pair(jl: JointLaw) -> (Model, Solver) {
    let (mut m, s) = pair_across(0.0, DVec2::new(0.0, -0.01), DVec2::new(0.0, 0.01), jl);
    m.joint_contacts[0].bonded = true;
    (m, s)
}

/// Returns the crack kind and the (σ, τ) of the step before the break.
fn load_until_break(m: &mut Model, s: &mut Solver, v: DVec2) -> (CrackKind, f64, f64) {
    let mut last = (0.0, 0.0);
    for _ in 0..200_000 {
        drive(m, s, v, 1);
        if let Some(b) = s.breaks().first() {
            return (b.kind, last.0, last.1);
        }
        let c = m.joint_contacts[0];
        last = (c.normal_force / c.area, c.shear_force.abs() / c.area);
    }
    panic!("never broke");
}

/// A bonded joint pulled apart breaks in tension at σc; each step adds kn·v·Δt = 1e-2 MPa to a
/// 2 MPa strength, so the last stress before the break is within 0.5 % of it.
#[test]
fn a_bonded_joint_breaks_in_tension_at_its_tensile_strength() {
    let mut jl = law(0.5);
    jl.tensile_strength = 2e6;
    let (mut m, mut s) = bonded_pair(jl);
    let (kind, sigma, _) = load_until_break(&mut m, &mut s, DVec2::new(0.0, 1e-1));
    assert_eq!(kind, CrackKind::JointTensile);
    assert!((-sigma / 2e6 - 1.0).abs() < 0.01, "σ {sigma}");
}

/// A bonded joint under compression σ, sheared along its plane, breaks at τ = c + σ·tan φb.
#[test]
fn a_bonded_joint_breaks_in_shear_at_cohesion_plus_friction() {
    let mut jl = law(0.5);
    jl.cohesion = 3e6;
    jl.tan_bond_friction = 0.4;
    let (mut m, mut s) = bonded_pair(jl);
    drive(&mut m, &mut s, DVec2::new(0.0, -0.5), 1); // close the joint by 0.5 µm: σ > 0
    let sigma = m.joint_contacts[0].normal_force / m.joint_contacts[0].area;
    assert!(sigma > 0.0);
    let (kind, _, tau) = load_until_break(&mut m, &mut s, DVec2::new(1e-1, 0.0));
    assert_eq!(kind, CrackKind::JointShear);
    let strength = 3e6 + sigma * 0.4;
    assert!(
        (tau / strength - 1.0).abs() < 0.01,
        "τ {tau}, c + σ tan φ = {strength}"
    );
    // Afterwards it slides at μ·Fn.
    drive(&mut m, &mut s, DVec2::new(1e-1, 0.0), 10);
    let c = m.joint_contacts[0];
    assert!((c.shear_force.abs() / (0.5 * c.normal_force) - 1.0).abs() < 1e-12);
}

/// The weak-plane reading of the same contact: pressing the upper disk straight down across the
/// 30° joint acts along the centre line (vertical) as an ordinary contact does, with the joint's
/// stiffness, ΔFn = kn·A·|v|·t and no shear; and sliding the disk sideways over the horizontal
/// joint, its normal force changes as it rides over (it does not keep Fn as the smooth joint
/// does), while its shear force stays within μ·Fn.
#[test]
fn the_weak_plane_reading_acts_along_the_centre_line() {
    let weak = |friction| JointLaw {
        reading: JointReading::WeakPlane,
        ..law(friction)
    };
    let angle = 30f64.to_radians();
    let (mut m, mut s) = pair_across(
        angle,
        DVec2::new(0.0, -0.0099),
        DVec2::new(0.0, 0.0099),
        weak(10.0),
    );
    let start = m.joint_contacts[0];
    assert!(
        (start.normal - DVec2::Y).length() < 1e-15,
        "{:?}",
        start.normal
    );
    let v = DVec2::new(0.0, -1e-3);
    let steps = 1000;
    drive(&mut m, &mut s, v, steps);
    let c = m.joint_contacts[0];
    let dfn = KN_AREA * c.area * 1e-3 * steps as f64 * DT;
    assert!(
        ((c.normal_force - start.normal_force) / dfn - 1.0).abs() < 1e-9,
        "ΔFn {} vs {dfn}",
        c.normal_force - start.normal_force
    );
    assert!(c.shear_force.abs() < 1e-9 * dfn, "Fs {}", c.shear_force);

    let p1 = DVec2::new(0.006, 0.009);
    let (mut m, mut s) = pair_across(0.0, DVec2::new(0.0, -0.009), p1, weak(0.5));
    drive(&mut m, &mut s, DVec2::new(0.0, -1.0), 1);
    let fn0 = m.joint_contacts[0].normal_force;
    drive(&mut m, &mut s, DVec2::new(-1.0, 0.0), 2000);
    let c = m.joint_contacts[0];
    assert!(
        (c.normal_force - fn0).abs() > 0.1 * fn0,
        "Fn {fn0} -> {}",
        c.normal_force
    );
    assert!(c.shear_force.abs() <= 0.5 * c.normal_force * (1.0 + 1e-12));
}
