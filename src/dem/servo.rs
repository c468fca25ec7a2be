//! Walls held at a stress: each wall's velocity set every step from the servo law
//! (`walls::Servo`) and the load the solver measured on it — the isotropic stress of genesis,
//! the confinement of a biaxial test.

use crate::dem::model::Model;
use crate::dem::solver::Solver;
use crate::dem::walls::Servo;

/// Sets the velocity of each wall in `slots` from the servo, with the loaded length `length`
/// (× thickness) as its area; returns the mean compressive stress on them (of the last step), Pa.
pub fn hold_walls(
    model: &mut Model,
    solver: &Solver,
    slots: &[usize],
    length: f64,
    servo: &Servo,
) -> f64 {
    let area = length * model.particles.thickness;
    let dt = model.dt;
    let mut sum = 0.0;
    for &k in slots {
        let wall = model.walls[k];
        let load = solver.wall_load(k);
        let stress = load.stress(wall.normal, area);
        sum += stress;
        model.walls[k].vel = servo.velocity(&wall, stress, area, load.stiffness, dt);
    }
    sum / slots.len().max(1) as f64
}
