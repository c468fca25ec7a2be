//! Run-time guards: a cheap look at the state for a numerical blow-up, so that a diverging run
//! stops with a diagnosis instead of writing numbers as if they were results.
//!
//! A sound explicit DEM step moves a particle by a small fraction of its radius (overlaps are
//! ~10⁻³ R, and a particle at the speed of a 1 m/s platen moves ~10⁻⁴ R per step). A particle
//! whose position, velocity or spin is not finite, or that moves more than its own radius in one
//! step, means the integration has left the physics: the time step is above the critical one
//! (a stiffness or density changed after it was chosen), an overlap grew beyond a radius (a wall
//! driven faster than the contacts can push back), or a force law produced nonsense. The check
//! is one pass over the particles; the job runs it every `GUARD_INTERVAL` steps.

use crate::dem::model::Model;
use glam::DVec2;

/// Steps between two looks at the state (one pass over the particles: well under 1 % of the
/// steps between them).
pub const GUARD_INTERVAL: u64 = 500;

/// The first sign of a blow-up.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    pub particle: usize,
    /// What is wrong with it.
    pub what: String,
    pub pos: DVec2,
    pub vel: DVec2,
}

/// The first particle (in index order) whose state is not finite or that moves more than its
/// radius in one step; `None` when all are sound.
pub fn check(model: &Model) -> Option<Divergence> {
    let p = &model.particles;
    let dt = model.dt;
    p.body.iter().enumerate().find_map(|(i, b)| {
        let r = p.radius[i];
        let what = if !(b.pos.is_finite() && b.vel.is_finite() && b.spin.is_finite()) {
            "its position, velocity or spin is not a finite number".to_string()
        } else if b.vel.length() * dt > r || b.spin.abs() * dt * r > r {
            format!(
                "it moves {:.3} of its radius per step (a sound step moves a small fraction)",
                (b.vel.length() * dt).max(b.spin.abs() * dt * r) / r
            )
        } else {
            return None;
        };
        Some(Divergence {
            particle: i,
            what,
            pos: b.pos,
            vel: b.vel,
        })
    })
}
