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
    use crate::dem::contacts::Geometry;
    use crate::dem::particles::perp;
    // A pair's force on j, added at each particle's contact arm (the resultant at the contact
    // point: a flat joint's couple carries no net force, and the average counts forces).
    let mut pair = |i: usize, j: usize, g: Geometry, on_j: DVec2| {
        if inside(i) {
            add(g.normal * g.arm_i, -on_j);
        }
        if inside(j) {
            add(-g.normal * g.arm_j, on_j);
        }
    };
    let geometry =
        |i: usize, j: usize| Geometry::of(p.body[i].pos, p.radius[i], p.body[j].pos, p.radius[j]);
    for k in 0..model.contacts.len() {
        let Some((g, fn_, fs)) = model.contact_forces(k) else {
            continue;
        };
        let c = &model.contacts[k];
        pair(
            c.i as usize,
            c.j as usize,
            g,
            g.normal * fn_ + perp(g.normal) * fs,
        );
    }
    for c in &model.joint_contacts {
        let (fn_, fs) = c.transmitted();
        let (i, j) = (c.i as usize, c.j as usize);
        if let Some(g) = geometry(i, j).filter(|_| fn_ != 0.0 || fs != 0.0) {
            pair(i, j, g, c.normal * fn_ + perp(c.normal) * fs);
        }
    }
    for c in &model.flat_joints {
        let (fn_, fs, _) = c.transmitted();
        let (i, j) = (c.i as usize, c.j as usize);
        if let Some(g) = geometry(i, j).filter(|_| fn_ != 0.0 || fs != 0.0) {
            pair(i, j, g, g.normal * fn_ + perp(g.normal) * fs);
        }
    }
    for (slot, w) in model.walls.iter().enumerate() {
        for i in 0..p.len() {
            let d = w.distance(p.body[i].pos);
            if inside(i) && d < p.radius[i] {
                let fn_ = w.law.kn * (p.radius[i] - d);
                let force = w.normal * fn_ + perp(w.normal) * model.wall_shear[i][slot];
                add(-w.normal * d, force);
            }
        }
    }
    let volume = (hi.x - lo.x) * (hi.y - lo.y) * p.thickness;
    -sum * (1.0 / volume)
}
