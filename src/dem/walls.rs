//! Rigid walls: the loading platens and, during genesis, the confining box.
//!
//! A wall is an infinite straight line with an inward unit normal, moved with a prescribed
//! velocity. Particle–wall contacts follow the same linear law as grain contacts (wall and particle
//! stiffness in series, Coulomb friction, never bonded). Two ways to drive a wall:
//! - velocity control with a linear start-up ramp, so a platen does not hit the specimen with a
//!   step change in speed (which would send a stress wave through it);
//! - a stress servo (PFC's): each step the wall speed is G·(σ_measured − σ_target), with the gain
//!   G = α·A / (k_wall·Δt) chosen so that the wall would remove the error in 1/α steps given the
//!   current contact stiffness on it, capped at a maximum speed.

use crate::dem::contacts::LinearLaw;
use crate::dem::particles::{perp, Body};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Which side of the specimen a wall bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallRole {
    BottomPlaten,
    TopPlaten,
    Left,
    Right,
}

/// A rigid straight wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub role: WallRole,
    /// A point on the wall, m.
    pub point: DVec2,
    /// Unit normal pointing into the specimen.
    pub normal: DVec2,
    /// Velocity, m/s.
    pub vel: DVec2,
    /// Contact law for particle–wall contacts (stiffness already in series).
    pub law: LinearLaw,
}

impl Wall {
    pub fn new(role: WallRole, point: DVec2, law: LinearLaw) -> Self {
        let normal = match role {
            WallRole::BottomPlaten => DVec2::Y,
            WallRole::TopPlaten => -DVec2::Y,
            WallRole::Left => DVec2::X,
            WallRole::Right => -DVec2::X,
        };
        Self {
            role,
            point,
            normal,
            vel: DVec2::ZERO,
            law,
        }
    }

    /// Signed distance of a point from the wall, positive inside, m.
    #[inline]
    pub fn distance(&self, p: DVec2) -> f64 {
        (p - self.point).dot(self.normal)
    }

    /// The position of the wall along its normal axis (y for platens, x for side walls), m.
    pub fn coordinate(&self) -> f64 {
        self.point.dot(self.normal.abs())
    }
}

/// The force on a particle from a wall, with its moment; updates the shear history `fs`.
/// Returns (force on particle, moment on particle).
#[inline]
pub fn wall_contact(wall: &Wall, body: &Body, radius: f64, fs: &mut f64, dt: f64) -> (DVec2, f64) {
    let d = wall.distance(body.pos);
    let overlap = radius - d;
    if overlap <= 0.0 {
        *fs = 0.0;
        return (DVec2::ZERO, 0.0);
    }
    let n = wall.normal;
    let t = perp(n);
    // The contact point is at distance d from the centre, against the normal: r = -d·n, so the
    // surface velocity from spin is spin × r = -d·spin·t.
    let vs = (body.vel - wall.vel).dot(t) - d * body.spin;
    let fn_ = wall.law.kn * overlap;
    let mut s = *fs - wall.law.ks * vs * dt;
    let limit = wall.law.friction * fn_;
    if s.abs() > limit {
        s = limit.copysign(s);
    }
    *fs = s;
    (n * fn_ + t * s, -d * s)
}

/// A stress servo for one wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Servo {
    /// Target compressive stress on the wall, Pa.
    pub target: f64,
    /// Relaxation factor α in (0, 1]; 0.5 by default as PFC's examples.
    pub relaxation: f64,
    /// Speed cap, m/s.
    pub max_speed: f64,
}

impl Servo {
    /// The wall velocity that moves the measured stress toward the target.
    /// `stress` is the compressive stress on the wall (Pa), `area` the loaded area (m²),
    /// `contact_stiffness` the summed normal stiffness of the wall's contacts (N/m).
    pub fn velocity(
        &self,
        wall: &Wall,
        stress: f64,
        area: f64,
        contact_stiffness: f64,
        dt: f64,
    ) -> DVec2 {
        let error = stress - self.target;
        let speed = if contact_stiffness > 0.0 {
            self.relaxation * area * error / (contact_stiffness * dt)
        } else {
            -self.max_speed // no contact: close in
        };
        // Too much stress: move out, against the inward normal.
        -wall.normal * speed.clamp(-self.max_speed, self.max_speed)
    }
}

/// Linear start-up ramp of a speed over `ramp_steps` steps.
pub fn ramped_speed(speed: f64, step: u64, ramp_steps: u64) -> f64 {
    if ramp_steps == 0 || step >= ramp_steps {
        speed
    } else {
        speed * step as f64 / ramp_steps as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(friction: f64) -> LinearLaw {
        LinearLaw {
            kn: 1e8,
            ks: 1e8,
            friction,
            rolling: 0.0,
        }
    }

    #[test]
    fn a_particle_pressed_on_the_bottom_platen_is_pushed_up() {
        let w = Wall::new(WallRole::BottomPlaten, DVec2::ZERO, law(0.0));
        let b = Body {
            pos: DVec2::new(0.3, 0.9),
            ..Default::default()
        };
        let mut fs = 0.0;
        let (f, m) = wall_contact(&w, &b, 1.0, &mut fs, 1e-6);
        assert!((f.y - 1e8 * 0.1).abs() < 1e-3);
        assert_eq!(f.x, 0.0);
        assert_eq!(m, 0.0);
    }

    #[test]
    fn the_servo_backs_off_when_the_stress_is_too_high() {
        let w = Wall::new(WallRole::TopPlaten, DVec2::new(0.0, 1.0), law(0.0));
        let s = Servo {
            target: 1e5,
            relaxation: 0.5,
            max_speed: 1.0,
        };
        let v = s.velocity(&w, 2e5, 1.0, 1e9, 1e-7);
        assert!(v.y > 0.0, "top platen must move up, got {v}");
        let v = s.velocity(&w, 0.5e5, 1.0, 1e9, 1e-7);
        assert!(v.y < 0.0);
    }

    #[test]
    fn ramp_is_linear_then_flat() {
        assert_eq!(ramped_speed(2.0, 0, 10), 0.0);
        assert_eq!(ramped_speed(2.0, 5, 10), 1.0);
        assert_eq!(ramped_speed(2.0, 50, 10), 2.0);
    }
}
