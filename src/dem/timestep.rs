//! The time step of an explicit scheme: the rule a phase runs under, and the critical step of
//! the current contact network.
//!
//! The critical step is the smallest over particles of √(m/k_tran) and √(I/k_rot), with k_tran the
//! sum of the larger of kn, ks over the particle's contacts (at least one contact's worth, so a
//! particle that is free now is safe when it lands) and k_rot the sum of ks·arm²; joint contacts,
//! flat-jointed interfaces (their bending stiffness included) and walls add theirs. `Auto` takes
//! a safety factor of it.

use crate::dem::model::Model;

/// Time-step rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// safety × critical step, re-evaluated at each neighbour rebuild.
    Auto { safety: f64 },
    /// A fixed step, s.
    Fixed(f64),
}

/// The critical time step of the current contact network, s.
pub fn critical_timestep(model: &Model) -> f64 {
    let p = &model.particles;
    let n = p.len();
    let law = model.law;
    let k_one = law.kn.max(law.ks);
    let mut k_tran = vec![0.0; n];
    let mut k_rot = vec![0.0; n];
    for k in 0..model.contacts.len() {
        if let Some(g) = model.geometry(k) {
            let c = &model.contacts[k];
            if c.bond.is_some() || g.overlap > 0.0 {
                let (i, j) = (c.i as usize, c.j as usize);
                k_tran[i] += k_one;
                k_tran[j] += k_one;
                k_rot[i] += law.ks * g.arm_i * g.arm_i;
                k_rot[j] += law.ks * g.arm_j * g.arm_j;
            }
        }
    }
    if let Some(jl) = &model.joint_law {
        for c in &model.joint_contacts {
            let (i, j) = (c.i as usize, c.j as usize);
            let k = jl.kn.max(jl.ks) * c.area;
            k_tran[i] += k;
            k_tran[j] += k;
            k_rot[i] += jl.ks * c.area * p.radius[i] * p.radius[i];
            k_rot[j] += jl.ks * c.area * p.radius[j] * p.radius[j];
        }
    }
    // A flat joint: the whole interface's stiffness in translation, and in rotation its shear
    // at the arms plus the bending stiffness kn·t·(2R̄)³/12 of the interface.
    for c in &model.flat_joints {
        let (i, j) = (c.i as usize, c.j as usize);
        let area = 2.0 * c.half_length * p.thickness;
        let k = c.kn.max(c.ks) * area;
        let bending = c.kn * p.thickness * (2.0 * c.half_length).powi(3) / 12.0;
        k_tran[i] += k;
        k_tran[j] += k;
        k_rot[i] += c.ks * area * p.radius[i] * p.radius[i] + bending;
        k_rot[j] += c.ks * area * p.radius[j] * p.radius[j] + bending;
    }
    for w in &model.walls {
        let kw = w.law.kn.max(w.law.ks);
        for i in 0..n {
            let d = w.distance(p.body[i].pos);
            if d < p.radius[i] {
                k_tran[i] += kw;
                k_rot[i] += w.law.ks * d * d;
            }
        }
    }
    let mut dt = f64::INFINITY;
    for i in 0..n {
        let kt = k_tran[i].max(k_one);
        let kr = k_rot[i].max(law.ks * p.radius[i] * p.radius[i]);
        dt = dt
            .min((p.mass[i] / kt).sqrt())
            .min((p.inertia[i] / kr).sqrt());
    }
    dt
}
