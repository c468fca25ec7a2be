//! Neighbours: the cell-grid search for candidate pairs, and the merge that carries each
//! surviving pair's history (shear forces, bonds, joint and flat-joint state) into the new
//! candidate lists. The solver calls both when a particle has moved half its skin.

use crate::dem::contacts::{Contact, Geometry};
use crate::dem::flat_joint::FlatJointContact;
use crate::dem::joints::{joint_between, JointContact};
use crate::dem::model::Model;
use glam::DVec2;
use rayon::prelude::*;

/// All pairs (i < j) whose surfaces are closer than `skin`, sorted by (i, j).
pub fn find_pairs(
    bodies: &[crate::dem::particles::Body],
    radius: &[f64],
    skin: f64,
) -> Vec<(u32, u32)> {
    let n = bodies.len();
    if n == 0 {
        return Vec::new();
    }
    let r_max = radius.iter().cloned().fold(0.0, f64::max);
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for b in bodies {
        lo = lo.min(b.pos);
        hi = hi.max(b.pos);
    }
    // A particle flung far away (a state about to blow up, which the guard then reports) must
    // not make a grid of more cells than memory holds: past 4 cells a particle the cells grow.
    let span = hi - lo;
    let limit = 4.0 * n as f64 + 16.0;
    let mut cell = 2.0 * r_max + skin;
    let cells = span.x / cell * span.y / cell;
    if cells.is_nan() || cells > limit {
        cell = if span.is_finite() {
            cell.max((span.x * span.y / limit).sqrt())
                .max(span.x.max(span.y) / limit)
        } else {
            f64::INFINITY
        };
    }
    let nx = (((hi.x - lo.x) / cell) as usize + 1).max(1);
    let ny = (((hi.y - lo.y) / cell) as usize + 1).max(1);
    let cell_of = |p: DVec2| -> (usize, usize) {
        let cx = (((p.x - lo.x) / cell) as usize).min(nx - 1);
        let cy = (((p.y - lo.y) / cell) as usize).min(ny - 1);
        (cx, cy)
    };
    let mut start = vec![0u32; nx * ny + 1];
    let cells: Vec<(usize, usize)> = bodies.iter().map(|b| cell_of(b.pos)).collect();
    for &(cx, cy) in &cells {
        start[cy * nx + cx + 1] += 1;
    }
    for k in 0..nx * ny {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; n];
    for (i, &(cx, cy)) in cells.iter().enumerate() {
        let c = cy * nx + cx;
        items[fill[c] as usize] = i as u32;
        fill[c] += 1;
    }
    (0..n)
        .into_par_iter()
        .with_min_len(512)
        .flat_map_iter(|i| {
            let (cx, cy) = cells[i];
            let pi = bodies[i].pos;
            let ri = radius[i];
            let mut near: Vec<u32> = Vec::new();
            for y in cy.saturating_sub(1)..(cy + 2).min(ny) {
                for x in cx.saturating_sub(1)..(cx + 2).min(nx) {
                    let c = y * nx + x;
                    for &j in &items[start[c] as usize..start[c + 1] as usize] {
                        if (j as usize) <= i {
                            continue;
                        }
                        let reach = ri + radius[j as usize] + skin;
                        if (bodies[j as usize].pos - pi).length_squared() < reach * reach {
                            near.push(j);
                        }
                    }
                }
            }
            near.sort_unstable();
            near.into_iter().map(move |j| (i as u32, j))
        })
        .collect()
}

/// The new candidate lists (grain contacts, joint contacts) with the history of the old ones
/// carried over. A pair keeps the list it was in; a new pair goes to the joint list when a joint
/// crosses its centre line. Bonded pairs that are no longer candidates are kept.
pub(crate) fn merge_history(
    model: &Model,
    fresh: &[(u32, u32)],
) -> (Vec<Contact>, Vec<JointContact>, Vec<FlatJointContact>) {
    let old = &model.contacts;
    let old_joint = &model.joint_contacts;
    let old_flat = &model.flat_joints;
    let mut flat = Vec::with_capacity(old_flat.len());
    let mut f = 0;
    let mut plain = Vec::with_capacity(fresh.len() + 16);
    let mut joint = Vec::with_capacity(old_joint.len() + 16);
    let (mut a, mut b) = (0, 0);
    let p = &model.particles;
    // Under the weak-plane reading a contact across a joint acts along its centre line.
    let weak_plane = model
        .joint_law
        .is_some_and(|l| l.reading == crate::dem::joints::JointReading::WeakPlane);
    let classify = |i: u32, j: u32| -> Option<JointContact> {
        if model.joints.is_empty() {
            return None;
        }
        let (pi, pj) = (p.body[i as usize].pos, p.body[j as usize].pos);
        let (k, joint_normal) = joint_between(&model.joints, pi, pj)?;
        let (ri, rj) = (p.radius[i as usize], p.radius[j as usize]);
        let g = Geometry::of(pi, ri, pj, rj)?;
        let normal = if weak_plane { g.normal } else { joint_normal };
        let area = crate::dem::bonds::bond_section(ri, rj, p.thickness);
        let kn = model.joint_law.map(|l| l.kn * area).unwrap_or(model.law.kn);
        // Start from the normal force the ordinary contact would carry, resolved on the joint
        // (with the joint's own stiffness for a gap, so a gap closes where it should).
        let start = if g.overlap > 0.0 {
            model.law.kn * g.overlap * g.normal.dot(normal)
        } else {
            kn * g.overlap * g.normal.dot(normal)
        };
        Some(JointContact::new(i, j, k, normal, area, start))
    };
    for &(i, j) in fresh {
        let key = (i, j);
        while a < old.len() && (old[a].i, old[a].j) < key {
            if old[a].bond.is_some() {
                plain.push(old[a]);
            }
            a += 1;
        }
        while b < old_joint.len() && (old_joint[b].i, old_joint[b].j) < key {
            if old_joint[b].bonded {
                joint.push(old_joint[b]);
            }
            b += 1;
        }
        while f < old_flat.len() && (old_flat[f].i, old_flat[f].j) < key {
            if old_flat[f].bonded() > 0 {
                flat.push(old_flat[f]);
            }
            f += 1;
        }
        if f < old_flat.len() && (old_flat[f].i, old_flat[f].j) == key {
            flat.push(old_flat[f]);
            f += 1;
        } else if a < old.len() && (old[a].i, old[a].j) == key {
            plain.push(old[a]);
            a += 1;
        } else if b < old_joint.len() && (old_joint[b].i, old_joint[b].j) == key {
            joint.push(old_joint[b]);
            b += 1;
        } else if let Some(jc) = classify(i, j) {
            joint.push(jc);
        } else {
            plain.push(Contact::new(i, j));
        }
    }
    plain.extend(old[a..].iter().filter(|c| c.bond.is_some()));
    joint.extend(old_joint[b..].iter().filter(|c| c.bonded));
    flat.extend(old_flat[f..].iter().filter(|c| c.bonded() > 0));
    (plain, joint, flat)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::bonds::ContactBond;

    /// A particle flung to 1e200 m (or to infinity) does not make the cell grid overflow: the
    /// cells grow, and the touching pair is still found.
    #[test]
    fn a_particle_flung_far_away_does_not_overflow_the_grid() {
        use crate::dem::particles::Body;
        let at = |x: f64, y: f64| Body {
            pos: DVec2::new(x, y),
            ..Default::default()
        };
        for far in [1e200, f64::INFINITY] {
            let bodies = [at(0.0, 0.0), at(1.9, 0.0), at(far, far)];
            let pairs = find_pairs(&bodies, &[1.0, 1.0, 1.0], 0.1);
            assert_eq!(pairs, vec![(0, 1)], "far = {far}");
        }
    }

    #[test]
    fn merge_keeps_history_of_surviving_pairs_and_bonded_ones() {
        let mut p = crate::dem::particles::Particles::new(1.0, 1.0);
        for k in 0..6 {
            p.push(DVec2::new(k as f64, 0.0), 0.4);
        }
        let law = crate::dem::contacts::LinearLaw {
            kn: 1.0,
            ks: 1.0,
            friction: 0.5,
            rolling: 0.0,
        };
        let mut model = Model::new(p, law, 0.0);
        let mut a = Contact::new(0, 1);
        a.shear_force = 3.0;
        let mut b = Contact::new(0, 5);
        b.bond = Some(ContactBond {
            normal_strength_n: 1.0,
            shear_strength_n: 1.0,
        });
        let c = Contact::new(2, 3);
        model.contacts = vec![a, b, c];
        let (merged, joints, _) = merge_history(&model, &[(0, 1), (1, 2)]);
        assert!(joints.is_empty());
        assert_eq!(merged.len(), 3);
        assert_eq!(merged[0].shear_force, 3.0);
        assert_eq!((merged[1].i, merged[1].j), (0, 5));
        assert_eq!((merged[2].i, merged[2].j), (1, 2));
    }
}
