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
