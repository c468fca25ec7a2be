//! The stress in a region of the specimen, measured from the contact forces: the Love–Weber
//! average σ = (1/V) Σ x_c ⊗ f_c over the particles whose centres lie in it. It is the second
//! reading of the stress beside the platen force (the two are compared in the tests), and what
//! genesis servos the isotropic stress on.

use crate::dem::model::Model;
use glam::{DMat2, DVec2};

/// Average stress tensor (compression positive, Pa) of the particles whose centres lie in the
/// rectangle [lo, hi], from their contact forces (grains and walls).
pub fn average_stress(model: &Model, lo: DVec2, hi: DVec2) -> DMat2 {
    let p = &model.particles;
    let inside = |i: usize| {
        let x = p.body[i].pos;
        x.x >= lo.x && x.x <= hi.x && x.y >= lo.y && x.y <= hi.y
    };
    let mut sum = DMat2::ZERO;
    let mut add = |arm: DVec2, force: DVec2| {
        // outer product arm ⊗ force: column j holds arm * force_j
        sum += DMat2::from_cols(arm * force.x, arm * force.y);
    };
    for k in 0..model.contacts.len() {
        let Some((g, fn_, fs)) = model.contact_forces(k) else {
            continue;
        };
        let c = &model.contacts[k];
        let (i, j) = (c.i as usize, c.j as usize);
        let t = crate::dem::particles::perp(g.normal);
        let on_j = g.normal * fn_ + t * fs;
        if inside(i) {
            add(g.normal * g.arm_i, -on_j);
        }
        if inside(j) {
            add(-g.normal * g.arm_j, on_j);
        }
    }
    for c in &model.joint_contacts {
        let (fn_, fs) = c.transmitted();
        if fn_ == 0.0 && fs == 0.0 {
            continue;
        }
        let (i, j) = (c.i as usize, c.j as usize);
        let Some(g) = crate::dem::contacts::Geometry::of(
            p.body[i].pos,
            p.radius[i],
            p.body[j].pos,
            p.radius[j],
        ) else {
            continue;
        };
        let on_j = c.normal * fn_ + crate::dem::particles::perp(c.normal) * fs;
        if inside(i) {
            add(g.normal * g.arm_i, -on_j);
        }
        if inside(j) {
            add(-g.normal * g.arm_j, on_j);
        }
    }
    for c in &model.flat_joints {
        let (fn_, fs, moment) = c.transmitted();
        if fn_ == 0.0 && fs == 0.0 && moment == 0.0 {
            continue;
        }
        let (i, j) = (c.i as usize, c.j as usize);
        let Some(g) = crate::dem::contacts::Geometry::of(
            p.body[i].pos,
            p.radius[i],
            p.body[j].pos,
            p.radius[j],
        ) else {
            continue;
        };
        // The resultant at the contact point: the couple of the element forces carries no net
        // force, and the average counts forces.
        let on_j = g.normal * fn_ + crate::dem::particles::perp(g.normal) * fs;
        if inside(i) {
            add(g.normal * g.arm_i, -on_j);
        }
        if inside(j) {
            add(-g.normal * g.arm_j, on_j);
        }
    }
    for (slot, w) in model.walls.iter().enumerate() {
        for i in 0..p.len() {
            let d = w.distance(p.body[i].pos);
            if inside(i) && d < p.radius[i] {
                let fn_ = w.law.kn * (p.radius[i] - d);
                let force = w.normal * fn_
                    + crate::dem::particles::perp(w.normal) * model.wall_shear[i][slot];
                add(-w.normal * d, force);
            }
        }
    }
    let volume = (hi.x - lo.x) * (hi.y - lo.y) * p.thickness;
    -sum * (1.0 / volume)
}
