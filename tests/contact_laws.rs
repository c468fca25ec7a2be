//! Two-body checks of the contact laws against exact results, through the full solver.

use glam::DVec2;
use rockdem::dem::bonds::{ContactBond, CrackKind};
use rockdem::dem::contacts::LinearLaw;
use rockdem::dem::model::Model;
use rockdem::dem::particles::Particles;
use rockdem::dem::solver::Solver;
use rockdem::dem::timestep::TimeStep;
use rockdem::dem::walls::{Wall, WallRole};

const KN: f64 = 1.0e8;

fn pair(gap: f64, density: f64, law: LinearLaw) -> Model {
    let mut p = Particles::new(1.0, density);
    p.push(DVec2::new(0.0, 0.0), 0.01);
    p.push(DVec2::new(0.02 + gap, 0.0), 0.01);
    Model::new(p, law, 0.0)
}

/// Two equal disks meet head-on with no damping: the contact lasts half a period of the reduced
/// mass on the contact spring, π√(m*/k), and the kinetic energy comes back. Δt = T/2000, so the
/// duration is resolved to 0.05 % (the 1 % tolerance is the issue's); central differences
/// conserve the energy of a linear spring to O(Δt²) ≈ 1e-6, far inside 0.1 %.
#[test]
fn two_disk_impact_lasts_pi_root_m_over_k_and_conserves_energy() {
    let law = LinearLaw {
        kn: KN,
        ks: KN,
        friction: 0.0,
        rolling: 0.0,
    };
    let mut m = pair(1e-4, 2700.0, law);
    let mass = m.particles.mass[0];
    let reduced = mass / 2.0;
    let duration = std::f64::consts::PI * (reduced / KN).sqrt();
    let dt = duration / 2000.0;
    let v = 1.0;
    m.particles.body[0].vel = DVec2::new(v, 0.0);
    m.particles.body[1].vel = DVec2::new(-v, 0.0);
    let e0 = m.particles.kinetic_energy();
    let mut s = Solver::new(0.005, TimeStep::Fixed(dt));
    let mut in_contact = 0u64;
    for _ in 0..20_000 {
        s.step(&mut m);
        if m.is_active(0) {
            in_contact += 1;
        }
        if in_contact > 0 && !m.is_active(0) {
            break;
        }
    }
    let measured = in_contact as f64 * dt;
    assert!(
        (measured / duration - 1.0).abs() < 0.01,
        "contact lasted {measured:e} s, theory {duration:e} s"
    );
    let e1 = m.particles.kinetic_energy();
    assert!((e1 / e0 - 1.0).abs() < 1e-3, "energy {e0} -> {e1}");
    assert!(m.particles.body[0].vel.x < 0.0 && m.particles.body[1].vel.x > 0.0);
}

/// Drives the two disks kinematically (masses huge, velocities reset every step) with relative
/// velocity `v_rel` of disk 1 against disk 0; returns the forces (Fn, Fs) of the last step before
/// the bond broke, and how it broke.
fn pull_until_break(mut m: Model, v_rel: DVec2, steps: usize) -> ((f64, f64), Option<CrackKind>) {
    let dt = 1e-6;
    let mut s = Solver::new(0.005, TimeStep::Fixed(dt));
    let mut last = (0.0, 0.0);
    for _ in 0..steps {
        m.particles.body[0].vel = DVec2::ZERO;
        m.particles.body[1].vel = v_rel;
        m.particles.body[0].spin = 0.0;
        m.particles.body[1].spin = 0.0;
        s.step(&mut m);
        if let Some(b) = s.breaks().first() {
            return (last, Some(b.kind));
        }
        if let Some((_, fn_, fs)) = m.contact_forces(0) {
            last = (fn_, fs);
        }
    }
    (last, None)
}

/// A bonded pair pulled apart breaks in tension when the tensile force reaches the normal
/// strength. Each step adds kn·v·Δt = 1e8·1e-3·1e-6 = 0.1 N to a 1000 N strength, so the last
/// force before the break is within 0.01 % of it; 1 % is the tolerance.
#[test]
fn a_bonded_pair_pulled_apart_breaks_at_its_tensile_strength() {
    let law = LinearLaw {
        kn: KN,
        ks: KN,
        friction: 0.5,
        rolling: 0.0,
    };
    let mut m = pair(0.0, 1e15, law);
    Solver::new(0.005, TimeStep::Fixed(1e-6)).prepare(&mut m);
    m.bond_touching_pairs(|_, _| ContactBond {
        normal_strength_n: 1000.0,
        shear_strength_n: 1e9,
    });
    let ((fn_, _), kind) = pull_until_break(m, DVec2::new(1e-3, 0.0), 100_000);
    assert_eq!(kind, Some(CrackKind::Tensile));
    assert!(
        (-fn_ / 1000.0 - 1.0).abs() < 0.01,
        "broke at tension {}",
        -fn_
    );
}

/// A bonded pair sheared breaks in shear when |Fs| reaches the shear strength, and then carries
/// at most μ·Fn as a frictional contact.
#[test]
fn a_bonded_pair_sheared_breaks_at_its_shear_strength_then_slides_at_mu() {
    let law = LinearLaw {
        kn: KN,
        ks: KN,
        friction: 0.5,
        rolling: 0.0,
    };
    let mut m = pair(-1e-5, 1e15, law); // overlap 1e-5 m: Fn = 1000 N
    Solver::new(0.005, TimeStep::Fixed(1e-6)).prepare(&mut m);
    m.bond_touching_pairs(|_, _| ContactBond {
        normal_strength_n: 1e9,
        shear_strength_n: 2000.0,
    });
    let ((_, fs), kind) = pull_until_break(m.clone(), DVec2::new(0.0, 1e-3), 100_000);
    assert_eq!(kind, Some(CrackKind::Shear));
    assert!(
        (fs.abs() / 2000.0 - 1.0).abs() < 0.01,
        "broke at shear {fs}"
    );

    // After the break the same motion slides at the friction limit.
    let dt = 1e-6;
    let mut s = Solver::new(0.005, TimeStep::Fixed(dt));
    for _ in 0..40_000 {
        m.particles.body[0].vel = DVec2::ZERO;
        m.particles.body[1].vel = DVec2::new(0.0, 1e-3);
        s.step(&mut m);
    }
    assert!(m.contacts[0].bond.is_none());
    let (_, fn_, fs) = m.contact_forces(0).unwrap();
    // The force was set to μ·Fn of the overlap at the start of the last step; the disks have
    // moved by v·Δt = 1e-9 m since, which changes Fn by a relative 1e-6 at most.
    assert!(
        (fs.abs() / (0.5 * fn_) - 1.0).abs() < 1e-5,
        "sliding Fs {fs}, μFn {}",
        0.5 * fn_
    );
}

/// A disk pressed on a platen that moves under it: it sticks while ks·δ < μ·Fn, then slides with
/// the shear force held at exactly μ·Fn.
#[test]
fn a_disk_on_a_platen_sticks_below_and_slides_at_mu() {
    let mu = 0.3;
    let law = LinearLaw {
        kn: KN,
        ks: KN,
        friction: mu,
        rolling: 0.0,
    };
    let mut p = Particles::new(1.0, 1e15);
    p.push(DVec2::new(0.0, 0.01 - 1e-5), 0.01); // overlap 1e-5: Fn = 1000 N
    let mut m = Model::new(p, law, 0.0);
    let mut wall = Wall::new(WallRole::BottomPlaten, DVec2::ZERO, law);
    wall.vel = DVec2::new(1e-3, 0.0);
    m.walls.push(wall);
    let dt = 1e-6;
    let mut s = Solver::new(0.005, TimeStep::Fixed(dt));
    let mut history = Vec::new();
    for _ in 0..10_000 {
        m.particles.body[0].vel = DVec2::ZERO;
        m.particles.body[0].spin = 0.0;
        s.step(&mut m);
        history.push(m.wall_shear[0][0]);
    }
    // Stick: after k steps the wall has slid k·v·Δt, so |Fs| = ks·k·v·Δt until μ·Fn = 300 N.
    let stick = history[999].abs();
    assert!(
        (stick - KN * 1000.0 * 1e-3 * dt).abs() < 1e-6,
        "stick force {stick}"
    );
    let slide = history.last().unwrap().abs();
    assert!(
        (slide / (mu * 1000.0) - 1.0).abs() < 1e-9,
        "slide force {slide}"
    );
    // The particle is dragged along with the wall (+x): the platen's tangent is −x, so Fs < 0.
    assert!(m.wall_shear[0][0] < 0.0);
}

/// Rolling resistance through the solver: two disks held in place, pressed together with
/// Fn = kn·U and spinning against each other with no friction, are braked by the rolling moment
/// alone. Their relative rotation (reduced inertia I/2) stops after the angle the energy balance
/// gives, ½(I/2)ω0² = M·θ − M²/(2kr) with M = μr·R̄·Fn and kr = ks·R̄² (the elastic ramp stores
/// M²/(2kr)), and their total angular momentum is kept (the moments on the two are equal and
/// opposite). Δt is 1/580 of the rolling spring's period: the stop angle is resolved to ω·Δt ≈
/// 5e-4 of itself, inside the 0.2 % asked.
#[test]
fn rolling_resistance_brakes_relative_rolling_at_mu_r_times_rbar_times_fn() {
    let mu_r = 0.1;
    let law = LinearLaw {
        kn: KN,
        ks: KN,
        friction: 0.0,
        rolling: mu_r,
    };
    let overlap = 1e-5;
    let mut m = pair(-overlap, 2700.0, law);
    let inertia = 0.5 * m.particles.mass[0] * 0.01f64.powi(2);
    let r_bar = 0.005;
    let moment = mu_r * r_bar * KN * overlap;
    let kr = KN * r_bar * r_bar;
    let omega0 = 100.0;
    m.particles.body[1].spin = omega0;
    let held: Vec<_> = m.particles.body.iter().map(|b| b.pos).collect();
    let mut s = Solver::new(0.005, TimeStep::Fixed(1e-6));
    let mut max_angle = 0.0f64;
    for _ in 0..5_000 {
        for (b, p) in m.particles.body.iter_mut().zip(&held) {
            b.pos = *p;
            b.vel = DVec2::ZERO;
        }
        s.step(&mut m);
        let [a, b] = [m.particles.body[0], m.particles.body[1]];
        max_angle = max_angle.max(b.rot - a.rot);
        assert!(
            ((a.spin + b.spin) / omega0 - 1.0).abs() < 1e-9,
            "angular momentum {} -> {}",
            omega0,
            a.spin + b.spin
        );
    }
    let theory = 0.5 * (0.5 * inertia) * omega0 * omega0 / moment + moment / (2.0 * kr);
    assert!(
        (max_angle / theory - 1.0).abs() < 2e-3,
        "stopped after {max_angle} rad, theory {theory} rad"
    );
    assert!(m.contacts[0].rolling_moment.abs() <= moment * (1.0 + 1e-12));
}
