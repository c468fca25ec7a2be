//! Rigid disks: the grains of the bonded-particle model.
//!
//! A disk of radius R and thickness t has mass ρπR²t and moment of inertia ½mR² about its axis.
//! The moving part of each particle (position, velocity, rotation, spin) sits in one `Body` so the
//! contact loop reads a particle's whole kinematic state from one cache line; the constant part
//! (radius, inverse mass and inertia) lives in parallel arrays.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The kinematic state of one disk.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
// One cache line a body: a 48-byte body would straddle two lines in every other particle.
#[repr(align(64))]
pub struct Body {
    /// Centre, m.
    pub pos: DVec2,
    /// Velocity, m/s (at the half step, as central differences keep it).
    pub vel: DVec2,
    /// Rotation angle, rad (counter-clockwise).
    pub rot: f64,
    /// Angular velocity, rad/s (counter-clockwise).
    pub spin: f64,
}

/// All disks of a model, as parallel arrays indexed by particle number.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    pub body: Vec<Body>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Moment of inertia about the disk axis, kg·m².
    pub inertia: Vec<f64>,
    /// 1/mass and 1/inertia, kept with them (the integrator multiplies, it does not divide).
    pub inv_mass: Vec<f64>,
    pub inv_inertia: Vec<f64>,
    /// Disk thickness t, m (the same for all, 1 m by default as PFC2D).
    pub thickness: f64,
    /// Density, kg/m³.
    pub density: f64,
}

impl Particles {
    pub fn new(thickness: f64, density: f64) -> Self {
        Self {
            thickness,
            density,
            ..Default::default()
        }
    }

    pub fn len(&self) -> usize {
        self.body.len()
    }

    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }

    /// Adds a disk at rest; returns its index.
    pub fn push(&mut self, pos: DVec2, radius: f64) -> usize {
        self.body.push(Body {
            pos,
            ..Default::default()
        });
        self.radius.push(0.0);
        self.mass.push(0.0);
        self.inertia.push(0.0);
        self.inv_mass.push(0.0);
        self.inv_inertia.push(0.0);
        let i = self.len() - 1;
        self.set_radius(i, radius);
        i
    }

    /// Changes a radius and the mass and inertia that follow from it.
    pub fn set_radius(&mut self, i: usize, radius: f64) {
        let mass = self.density * std::f64::consts::PI * radius * radius * self.thickness;
        self.radius[i] = radius;
        self.mass[i] = mass;
        self.inertia[i] = 0.5 * mass * radius * radius;
        self.inv_mass[i] = 1.0 / self.mass[i];
        self.inv_inertia[i] = 1.0 / self.inertia[i];
    }

    /// Keeps the particles for which `keep` is true, in their order; returns the map from old
    /// index to new (None for removed ones).
    pub fn retain(&mut self, keep: &[bool]) -> Vec<Option<u32>> {
        self.reorder(&(0..self.len()).filter(|&i| keep[i]).collect::<Vec<_>>())
    }

    /// Replaces the particles by `order[0], order[1], …` of the old ones; returns the map from old
    /// index to new.
    pub fn reorder(&mut self, order: &[usize]) -> Vec<Option<u32>> {
        let mut map = vec![None; self.len()];
        for (new, &old) in order.iter().enumerate() {
            map[old] = Some(new as u32);
        }
        self.body = order.iter().map(|&i| self.body[i]).collect();
        self.radius = order.iter().map(|&i| self.radius[i]).collect();
        self.mass = order.iter().map(|&i| self.mass[i]).collect();
        self.inertia = order.iter().map(|&i| self.inertia[i]).collect();
        self.inv_mass = order.iter().map(|&i| self.inv_mass[i]).collect();
        self.inv_inertia = order.iter().map(|&i| self.inv_inertia[i]).collect();
        map
    }

    /// Total area of the disks, m² (the solid area of the 2D porosity).
    pub fn solid_area(&self) -> f64 {
        self.radius
            .iter()
            .map(|r| std::f64::consts::PI * r * r)
            .sum()
    }

    /// Σ of each disk's area inside the rectangle [lo, hi], m² (exact: each disk's chord
    /// integrated in closed form, `disk_area_within`).
    pub fn solid_area_within(&self, lo: DVec2, hi: DVec2) -> f64 {
        self.body
            .iter()
            .zip(&self.radius)
            .map(|(b, &r)| disk_area_within(b.pos, r, lo, hi))
            .sum()
    }

    /// Translational plus rotational kinetic energy, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.body
            .iter()
            .zip(self.mass.iter().zip(&self.inertia))
            .map(|(b, (m, i))| 0.5 * m * b.vel.length_squared() + 0.5 * i * b.spin * b.spin)
            .sum()
    }
}

/// The 2D cross product a × b (the z component).
#[inline]
pub fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The unit normal turned a quarter counter-clockwise: the tangent of a contact.
#[inline]
pub fn perp(n: DVec2) -> DVec2 {
    DVec2::new(-n.y, n.x)
}

/// The area of the disk (centre `c`, radius `r`) inside the rectangle [lo, hi], m². With u = x − cx
/// and s(u) = √(r² − u²), the part of the chord at u below the line y = cy + d has length
/// s + clamp(d, −s, s); its integral over the rectangle's columns is closed-form through
/// ∫s du = (u·s + r²·asin(u/r)) / 2, and the area is that below the top edge less that below the
/// bottom edge.
pub fn disk_area_within(c: DVec2, r: f64, lo: DVec2, hi: DVec2) -> f64 {
    let a = (lo.x - c.x).clamp(-r, r);
    let b = (hi.x - c.x).clamp(-r, r);
    if b <= a || r <= 0.0 {
        return 0.0;
    }
    let chord = |u: f64| 0.5 * (u * (r * r - u * u).max(0.0).sqrt() + r * r * (u / r).asin());
    let s = |a: f64, b: f64| chord(b) - chord(a);
    let below = |d: f64| {
        let w = (r * r - d * d).max(0.0).sqrt();
        let (ia, ib) = (a.max(-w), b.min(w));
        let (inner_len, inner_s) = if ib > ia {
            (ib - ia, s(ia, ib))
        } else {
            (0.0, 0.0)
        };
        s(a, b) + d * inner_len + d.signum() * (s(a, b) - inner_s)
    };
    (below(hi.y - c.y) - below(lo.y - c.y)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A disk inside, cut in half by an edge, in a corner (a quarter), and the four quadrants
    /// of a cross summing to the whole: exact to rounding.
    #[test]
    fn a_disk_inside_a_rectangle_has_its_exact_area() {
        let (c, r) = (DVec2::new(0.3, -0.2), 0.1);
        let big = DVec2::splat(10.0);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-14;
        assert!(close(disk_area_within(c, r, -big, big), PI * r * r));
        let half = disk_area_within(c, r, DVec2::new(c.x, -10.0), big);
        assert!(close(half, 0.5 * PI * r * r), "{half}");
        let quarter = disk_area_within(c, r, c, big);
        assert!(close(quarter, 0.25 * PI * r * r), "{quarter}");
        let at = c + DVec2::new(0.03, -0.07);
        let parts: f64 = [
            (-big, at),
            (DVec2::new(at.x, -10.0), DVec2::new(10.0, at.y)),
            (DVec2::new(-10.0, at.y), DVec2::new(at.x, 10.0)),
            (at, big),
        ]
        .iter()
        .map(|(lo, hi)| disk_area_within(c, r, *lo, *hi))
        .sum();
        assert!(close(parts, PI * r * r), "{parts}");
        assert_eq!(disk_area_within(c, r, big * 0.5, big), 0.0);
        // A circular segment of height h = r/2: r²·acos(1/2) − (r/2)·√(r² − r²/4).
        let segment = disk_area_within(c, r, DVec2::new(-10.0, c.y + 0.5 * r), big);
        let exact = r * r * (0.5f64).acos() - 0.5 * r * (r * r - 0.25 * r * r).sqrt();
        assert!(close(segment, exact), "{segment} vs {exact}");
    }
}
