//! The packing: disks grown in a box of four walls into a dense assembly at a small isotropic
//! stress, the granular half of genesis (`specimen` bonds it and lays in the joints).
//!
//! After Potyondy & Cundall (2004, §3.1, steps 1–4): the disks are placed at 60 % of their radius
//! and grown to full size in five stages (frictionless, so the packing does not lock up loose);
//! the isotropic stress σ0 is installed by scaling all radii with the walls fixed and then held by
//! the wall servo; the floaters (particles with fewer than `min_contacts` contacts, walls
//! included) are either removed (by `specimen`) or, as PFC's genesis does, enlarged here in place
//! until they touch enough neighbours. Enlarging fills the rattlers' cages; removing leaves them
//! empty and raises the porosity. Either way the porosity is that of a jammed random packing of
//! the size distribution, whatever the radii were drawn for: a denser target only locks in a
//! stress that the isotropic-stress stage then releases (README, "Genesis and its porosity").

use crate::dem::model::Model;
use crate::dem::servo::hold_walls;
use crate::dem::solver::Solver;
use crate::dem::stress::average_stress;
use crate::dem::walls::{Servo, Wall, WallRole};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How one genesis stage ended. A stage that runs out of its step budget does not stop genesis
/// (the next stage starts from where it is), but the run says so: see `Specimen::unconverged`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageEnd {
    /// "expansion 3 of 5", "isotropic stress", "servo hold".
    pub stage: String,
    pub steps: u64,
    pub budget: u64,
    /// Whether the stage met its criterion (`reached` ≤ `target`) within its budget.
    pub converged: bool,
    /// The stage's measure at its end: kinetic / strain energy for the settling stages, the
    /// mean-stress error |σ − σ0| / σ0 for the isotropic stress, the particles still loose for
    /// the floater enlargement.
    pub reached: f64,
    pub target: f64,
}

/// Where genesis is, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GenesisStage {
    Expanding { stage: usize, of: usize },
    Servo { step: u64 },
    Settling,
}

pub const EXPANSION_STAGES: usize = 5;
pub const ISOTROPIC_STAGE: &str = "isotropic stress";
pub const FLOATER_STAGE: &str = "floaters enlarged";
const STEPS_PER_STAGE: u64 = 2000;
const STEPS_PER_STAGE_PER_DIAMETER: f64 = 14.0;
const EXPANSION_ENERGY_RATIO: f64 = 1e-2;
pub const SETTLED_ENERGY_RATIO: f64 = 1e-3;
const MAX_RADIUS_CHANGE: f64 = 0.0025;
pub const INITIAL_RADIUS_FACTOR: f64 = 0.6;
const SERVO_TOLERANCE: f64 = 0.25;
const RADIUS_ITERATIONS: usize = 25;
const STEPS_PER_RADIUS_ITERATION: u64 = 3000;
const STEPS_PER_ITERATION_PER_DIAMETER: f64 = 21.0;
const SERVO_HOLD_STEPS: u64 = 1_000;
/// Passes of floater enlargement.
const FLOATER_PASSES: usize = 3;
/// The obstacles nearest a floater's surface whose triples are tried as its cage's walls.
const CAGE_NEIGHBOURS: usize = 9;

/// The step budgets of the settling stages, which grow with the specimen's size in mean
/// diameters (a stress wave must cross it; 137 diameters for the default specimen).
#[derive(Debug, Clone, Copy)]
pub struct Budgets {
    pub stage_steps: u64,
    pub iteration_steps: u64,
}

impl Budgets {
    pub fn across(diameters: f64) -> Self {
        Self {
            stage_steps: STEPS_PER_STAGE.max((STEPS_PER_STAGE_PER_DIAMETER * diameters) as u64),
            iteration_steps: STEPS_PER_RADIUS_ITERATION
                .max((STEPS_PER_ITERATION_PER_DIAMETER * diameters) as u64),
        }
    }
}

/// Grows the disks from `INITIAL_RADIUS_FACTOR` of `final_radius` to full size in
/// `EXPANSION_STAGES` stages, settling after each.
pub fn expand(
    model: &mut Model,
    solver: &mut Solver,
    final_radius: &[f64],
    budgets: Budgets,
    progress: &mut dyn FnMut(GenesisStage),
) -> Vec<StageEnd> {
    let mut stages = Vec::new();
    for stage in 1..=EXPANSION_STAGES {
        progress(GenesisStage::Expanding {
            stage,
            of: EXPANSION_STAGES,
        });
        let f = INITIAL_RADIUS_FACTOR
            + (1.0 - INITIAL_RADIUS_FACTOR) * stage as f64 / EXPANSION_STAGES as f64;
        for (i, r) in final_radius.iter().enumerate() {
            model.particles.set_radius(i, r * f);
        }
        solver.invalidate();
        stages.push(settle(
            model,
            solver,
            format!("expansion {stage} of {EXPANSION_STAGES}"),
            EXPANSION_ENERGY_RATIO,
            budgets.stage_steps,
        ));
    }
    stages
}

/// Enlarges every floater in place (PFC's floater elimination) so that it touches
/// `min_contacts` neighbours; says how it ended and how many particles were enlarged. A floater
/// sits loose in a cage of its neighbours (and walls): it is moved to the centre of the largest
/// empty circle of that cage that holds its centre, and given that circle's radius plus the
/// overlap a contact carries at σ0. No cycling follows: at σ0 a contact's overlap is ~10⁻⁵ of a
/// radius, and any dynamics (a servo hold included) opens as many contacts as it closes, while
/// the bonds installed next hold the enlarged particles where they are. Up to `FLOATER_PASSES`
/// passes (one floater's new neighbour may be another); particles still loose after them (their
/// cage's empty circle is no larger than they are) go out as floaters, as without enlargement.
pub fn enlarge_floaters(
    model: &mut Model,
    solver: &mut Solver,
    min_contacts: usize,
    sigma0: f64,
    r_max: f64,
) -> (StageEnd, usize) {
    let mut enlarged = vec![false; model.particles.len()];
    solver.prepare(model);
    let mut loose = floaters(model, min_contacts);
    for _ in 0..FLOATER_PASSES {
        if loose.is_empty() {
            break;
        }
        let grid = Grid::of(model, 2.0 * r_max);
        let kn = model.law.kn;
        for &i in &loose {
            let Some(cage) = largest_empty_circle(model, &grid, i, 3.0 * r_max) else {
                continue;
            };
            if cage.radius <= model.particles.radius[i] {
                continue;
            }
            // The overlap of a contact carrying σ0 over a section of one diameter.
            let overlap = sigma0 * 2.0 * cage.radius * model.particles.thickness / kn;
            let b = &mut model.particles.body[i];
            b.pos = cage.centre;
            b.vel = DVec2::ZERO;
            b.spin = 0.0;
            model.particles.set_radius(i, cage.radius + overlap);
            enlarged[i] = true;
        }
        solver.invalidate();
        solver.prepare(model);
        loose = floaters(model, min_contacts);
    }
    let grown = enlarged.iter().filter(|e| **e).count();
    (
        StageEnd {
            stage: FLOATER_STAGE.into(),
            steps: 0,
            budget: 0,
            converged: loose.is_empty(),
            reached: loose.len() as f64,
            target: 0.0,
        },
        grown,
    )
}

/// The particles with fewer than `min_contacts` contacts, walls included.
pub fn floaters(model: &Model, min_contacts: usize) -> Vec<usize> {
    let c = model.coordination();
    (0..c.len()).filter(|&i| c[i] < min_contacts).collect()
}

/// A circle, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    pub centre: DVec2,
    pub radius: f64,
}

/// What a circle in a cage must stay clear of: a disk, or a wall (the side where its
/// `distance` is positive).
#[derive(Debug, Clone, Copy)]
pub enum Obstacle {
    Disk(Circle),
    Wall { normal: DVec2, offset: f64 },
}

impl Obstacle {
    /// The free distance from `x` to the obstacle's surface (negative inside it).
    fn clearance(&self, x: DVec2) -> f64 {
        match *self {
            Obstacle::Disk(c) => (x - c.centre).length() - c.radius,
            Obstacle::Wall { normal, offset } => normal.dot(x) - offset,
        }
    }
}

/// The circles tangent from outside to all three obstacles (Apollonius' problem, with walls as
/// lines): 0, 1 or 2 of them. Each disk gives |x − c|² = (R + r)², each wall n·x − d = r;
/// differences of the disk equations and the wall equations are linear in (x, r), which makes x
/// a linear function of r, and one disk equation is then a quadratic in r.
pub fn tangent_circles(obstacles: [Obstacle; 3]) -> Vec<Circle> {
    let disk = obstacles.iter().find_map(|o| match o {
        Obstacle::Disk(c) => Some(*c),
        Obstacle::Wall { .. } => None,
    });
    let Some(reference) = disk else {
        return Vec::new();
    };
    // Rows a·x + b·r = e.
    let mut rows: Vec<(DVec2, f64, f64)> = Vec::new();
    let mut skipped_reference = false;
    for o in obstacles {
        match o {
            Obstacle::Disk(c) if !skipped_reference && c == reference => skipped_reference = true,
            Obstacle::Disk(c) => rows.push((
                2.0 * (c.centre - reference.centre),
                2.0 * (c.radius - reference.radius),
                c.centre.length_squared()
                    - reference.centre.length_squared()
                    - (c.radius * c.radius - reference.radius * reference.radius),
            )),
            Obstacle::Wall { normal, offset } => rows.push((normal, -1.0, offset)),
        }
    }
    let (a1, b1, e1) = rows[0];
    let (a2, b2, e2) = rows[1];
    let det = a1.x * a2.y - a1.y * a2.x;
    let scale = a1.length() * a2.length();
    if det.abs() <= 1e-12 * scale {
        return Vec::new();
    }
    // x = u + v·r.
    let solve = |f1: f64, f2: f64| DVec2::new(f1 * a2.y - f2 * a1.y, a1.x * f2 - a2.x * f1) / det;
    let u = solve(e1, e2);
    let v = solve(-b1, -b2);
    let w = u - reference.centre;
    let qa = v.length_squared() - 1.0;
    let qb = 2.0 * (v.dot(w) - reference.radius);
    let qc = w.length_squared() - reference.radius * reference.radius;
    let roots: Vec<f64> = if qa.abs() < 1e-12 {
        vec![-qc / qb]
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return Vec::new();
        }
        let s = disc.sqrt();
        // The stable pair of roots.
        let q = -0.5 * (qb + qb.signum() * s);
        vec![q / qa, qc / q]
    };
    roots
        .into_iter()
        .filter(|r| r.is_finite() && *r > 0.0)
        .map(|r| Circle {
            centre: u + v * r,
            radius: r,
        })
        .collect()
}

/// The largest circle among `i`'s neighbours (particles within `reach` of it, and the walls)
/// that overlaps none of them and holds `i`'s centre: the empty part of `i`'s cage. Tried over
/// every triple of the `CAGE_NEIGHBOURS` obstacles nearest `i`'s surface.
fn largest_empty_circle(model: &Model, grid: &Grid, i: usize, reach: f64) -> Option<Circle> {
    let p = &model.particles;
    let at = p.body[i].pos;
    let mut near: Vec<(f64, Obstacle)> = grid
        .around(at, reach)
        .filter(|&j| j != i)
        .map(|j| {
            let c = Circle {
                centre: p.body[j].pos,
                radius: p.radius[j],
            };
            let o = Obstacle::Disk(c);
            (o.clearance(at), o)
        })
        .filter(|(gap, _)| *gap < reach)
        .collect();
    for w in &model.walls {
        let o = Obstacle::Wall {
            normal: w.normal,
            offset: w.normal.dot(w.point),
        };
        let gap = o.clearance(at);
        if gap < reach {
            near.push((gap, o));
        }
    }
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    let all: Vec<Obstacle> = near.iter().map(|n| n.1).collect();
    let cage = &all[..all.len().min(CAGE_NEIGHBOURS)];
    let mut best: Option<Circle> = None;
    for a in 0..cage.len() {
        for b in a + 1..cage.len() {
            for c in b + 1..cage.len() {
                for circle in tangent_circles([cage[a], cage[b], cage[c]]) {
                    let holds = (circle.centre - at).length() < circle.radius;
                    let slack = 1e-9 * circle.radius;
                    let empty = all
                        .iter()
                        .all(|o| o.clearance(circle.centre) >= circle.radius - slack);
                    if holds && empty && best.is_none_or(|b| circle.radius > b.radius) {
                        best = Some(circle);
                    }
                }
            }
        }
    }
    best
}

/// Particles binned in square cells, for the cage search.
struct Grid {
    lo: DVec2,
    cell: f64,
    columns: usize,
    rows: usize,
    members: Vec<Vec<usize>>,
}

impl Grid {
    fn of(model: &Model, cell: f64) -> Self {
        let (lo, hi) = model.extent();
        let columns = (((hi.x - lo.x) / cell) as usize) + 1;
        let rows = (((hi.y - lo.y) / cell) as usize) + 1;
        let mut members = vec![Vec::new(); columns * rows];
        let mut grid = Self {
            lo,
            cell,
            columns,
            rows,
            members: Vec::new(),
        };
        for (i, b) in model.particles.body.iter().enumerate() {
            let (cx, cy) = grid.cell_of(b.pos);
            members[cy * columns + cx].push(i);
        }
        grid.members = members;
        grid
    }

    fn cell_of(&self, x: DVec2) -> (usize, usize) {
        let c = ((x - self.lo) / self.cell).max(DVec2::ZERO);
        (
            (c.x as usize).min(self.columns - 1),
            (c.y as usize).min(self.rows - 1),
        )
    }

    /// The particles in the cells within `reach` of `x`.
    fn around(&self, x: DVec2, reach: f64) -> impl Iterator<Item = usize> + '_ {
        let (lo_x, lo_y) = self.cell_of(x - DVec2::splat(reach));
        let (hi_x, hi_y) = self.cell_of(x + DVec2::splat(reach));
        (lo_y..=hi_y)
            .flat_map(move |cy| (lo_x..=hi_x).map(move |cx| cy * self.columns + cx))
            .flat_map(move |k| self.members[k].iter().copied())
    }
}

/// Brings the packing to the isotropic stress `sigma0` by scaling all radii uniformly with the
/// walls fixed (Potyondy & Cundall's procedure), then holds it there with the wall servo while the
/// assembly settles. Says how the radius iterations ended.
///
/// The radius factor is found by Newton steps on the mean stress σ(f): if every radius is scaled
/// by f, each touching contact's overlap grows by (Ri + Rj)·Δf ≈ d·Δf, so
/// dσ/df ≈ Σ kn·d² / (2·A·t) over touching contacts (walls: kn·R²/(A·t) each).
pub fn install_isotropic_stress(
    model: &mut Model,
    solver: &mut Solver,
    sigma0: f64,
    r_min: f64,
    iteration_steps: u64,
    progress: &mut dyn FnMut(GenesisStage),
) -> StageEnd {
    let t = model.particles.thickness;
    let box_of = box_corners;
    let tolerance = SERVO_TOLERANCE * sigma0.max(1.0);
    let mut last: Option<(f64, f64)> = None; // (cumulative radius factor, mean stress)
    let mut factor = 1.0;
    let first_step = model.step;
    let mut error = f64::INFINITY;
    for iteration in 0..RADIUS_ITERATIONS {
        progress(GenesisStage::Servo { step: model.step });
        settle(
            model,
            solver,
            format!("radius iteration {iteration}"),
            SETTLED_ENERGY_RATIO,
            iteration_steps,
        );
        let (lo, hi) = box_of(model);
        let area = (hi.x - lo.x) * (hi.y - lo.y);
        let stress = average_stress(model, lo, hi);
        let mean = 0.5 * (stress.x_axis.x + stress.y_axis.y);
        error = (mean - sigma0).abs();
        if iteration > 0 && error <= tolerance {
            break;
        }
        let mut stiffness = 0.0;
        for k in 0..model.contacts.len() {
            if let Some(g) = model.geometry(k).filter(|g| g.overlap > 0.0) {
                let d = g.arm_i + g.arm_j;
                stiffness += model.law.kn * d * d;
            }
        }
        stiffness /= 2.0 * area * t;
        for w in &model.walls {
            for i in 0..model.particles.len() {
                let r = model.particles.radius[i];
                if w.distance(model.particles.body[i].pos) < r {
                    stiffness += w.law.kn * r * r / (area * t);
                }
            }
        }
        if stiffness <= 0.0 {
            break;
        }
        // Contacts open and the packing rearranges as the radii shrink, so the response is softer
        // than the contact estimate; the secant of the last two iterations (with a 25 % margin
        // against overshooting into an unjammed packing) says by how much.
        if let Some((f_prev, s_prev)) = last {
            let secant = (mean - s_prev) / (factor - f_prev);
            if secant.is_finite() && secant > 0.0 {
                stiffness = stiffness.min(1.25 * secant);
            }
        }
        last = Some((factor, mean));
        let df = ((sigma0 - mean) / stiffness).clamp(-MAX_RADIUS_CHANGE, MAX_RADIUS_CHANGE);
        factor *= 1.0 + df;
        for i in 0..model.particles.len() {
            let r = model.particles.radius[i];
            model.particles.set_radius(i, r * (1.0 + df));
        }
        solver.invalidate();
    }
    hold_isotropic_stress(model, solver, sigma0, r_min);
    StageEnd {
        stage: ISOTROPIC_STAGE.into(),
        steps: model.step - first_step,
        budget: RADIUS_ITERATIONS as u64 * iteration_steps + SERVO_HOLD_STEPS,
        converged: error <= tolerance,
        reached: error / sigma0.max(1.0),
        target: tolerance / sigma0.max(1.0),
    }
}

/// Holds the isotropic stress `sigma0` on all four walls with the wall servo for
/// `SERVO_HOLD_STEPS` steps while the assembly comes to rest, then stops the walls.
fn hold_isotropic_stress(model: &mut Model, solver: &mut Solver, sigma0: f64, r_min: f64) {
    let box_of = box_corners;
    let max_speed = 1e-4 * r_min / model.dt.max(1e-30);
    let servo = Servo {
        target: sigma0,
        relaxation: 0.2,
        max_speed,
    };
    let slots_of = |m: &Model, platens: bool| -> Vec<usize> {
        (0..m.walls.len())
            .filter(|&k| {
                let platen = matches!(
                    m.walls[k].role,
                    WallRole::BottomPlaten | WallRole::TopPlaten
                );
                platen == platens
            })
            .collect()
    };
    let (platens, sides) = (slots_of(model, true), slots_of(model, false));
    for _ in 0..SERVO_HOLD_STEPS {
        let (lo, hi) = box_of(model);
        hold_walls(model, solver, &platens, hi.x - lo.x, &servo);
        hold_walls(model, solver, &sides, hi.y - lo.y, &servo);
        solver.step(model);
    }
    for w in &mut model.walls {
        w.vel = DVec2::ZERO;
    }
}

/// Cycles until the kinetic energy is below `ratio` × the strain energy (checked every 100 steps,
/// at least 200 steps), or `max_steps`; says how it ended.
pub fn settle(
    model: &mut Model,
    solver: &mut Solver,
    stage: String,
    ratio: f64,
    max_steps: u64,
) -> StageEnd {
    let mut steps = 0;
    let at_rest = |m: &Model| m.particles.kinetic_energy() <= ratio * m.strain_energy();
    while steps < max_steps {
        for _ in 0..100 {
            solver.step(model);
        }
        steps += 100;
        if steps >= 200 && at_rest(model) {
            break;
        }
    }
    StageEnd {
        stage,
        steps,
        budget: max_steps,
        converged: at_rest(model),
        reached: model.particles.kinetic_energy() / model.strain_energy(),
        target: ratio,
    }
}

/// The corners of the genesis box (the four walls), m.
pub fn box_corners(model: &Model) -> (DVec2, DVec2) {
    let c = |r| model.wall(r).map(|w: &Wall| w.coordinate()).unwrap_or(0.0);
    (
        DVec2::new(c(WallRole::Left), c(WallRole::BottomPlaten)),
        DVec2::new(c(WallRole::Right), c(WallRole::TopPlaten)),
    )
}

/// The kept particles in row-major order of a grid of square cells of side `cell`.
pub fn cell_order(model: &Model, kept: &[usize], cell: f64) -> Vec<usize> {
    let (lo, _) = model.extent();
    let key = |i: usize| {
        let p = model.particles.body[i].pos - lo;
        ((p.y / cell) as u64, (p.x / cell) as u64, i)
    };
    let mut order = kept.to_vec();
    order.sort_by_key(|&i| key(i));
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::contacts::LinearLaw;
    use crate::dem::particles::Particles;

    fn disk(x: f64, y: f64, radius: f64) -> Obstacle {
        Obstacle::Disk(Circle {
            centre: DVec2::new(x, y),
            radius,
        })
    }

    /// Three touching unit disks: the circle in their gap is the inner Soddy circle, radius
    /// 2/√3 − 1, at the centroid (the outer solution, radius 2/√3 + 1 about the same centre, is
    /// the one tangent from inside and is not returned).
    #[test]
    fn the_circle_between_three_touching_disks_is_soddys() {
        let h = 3f64.sqrt();
        let found = tangent_circles([disk(-1.0, 0.0, 1.0), disk(1.0, 0.0, 1.0), disk(0.0, h, 1.0)]);
        let r = 2.0 / h - 1.0;
        let centroid = DVec2::new(0.0, h / 3.0);
        assert!(
            found
                .iter()
                .any(|c| (c.radius - r).abs() < 1e-12 && (c.centre - centroid).length() < 1e-12),
            "{found:?}"
        );
    }

    /// Two walls (x = 0 and y = 0) and a unit disk at (3, 3): the circle in the corner has its
    /// centre at (r, r) with √2·(3 − r) = 1 + r.
    #[test]
    fn the_circle_in_a_corner_touches_both_walls_and_the_disk() {
        let wall = |normal: DVec2| Obstacle::Wall {
            normal,
            offset: 0.0,
        };
        let found = tangent_circles([wall(DVec2::X), wall(DVec2::Y), disk(3.0, 3.0, 1.0)]);
        let s = 2f64.sqrt();
        let r = (3.0 * s - 1.0) / (s + 1.0);
        assert!(
            found
                .iter()
                .any(|c| (c.radius - r).abs() < 1e-12
                    && (c.centre - DVec2::splat(r)).length() < 1e-12),
            "{found:?}"
        );
    }

    /// A small disk loose among three touching disks is enlarged to the Soddy circle (plus σ0's
    /// overlap) and then touches all three. (`min_contacts` 1 here, so that only it is a floater:
    /// the cage disks have two contacts each.)
    #[test]
    fn a_floater_is_enlarged_into_contact_with_its_cage() {
        let h = 3f64.sqrt();
        let mut p = Particles::new(1.0, 2650.0);
        for (x, y) in [(-1.0, 0.0), (1.0, 0.0), (0.0, h)] {
            p.push(DVec2::new(x, y), 1.0);
        }
        p.push(DVec2::new(0.02, h / 3.0 - 0.01), 0.05);
        let law = LinearLaw::between_equal_particles(1e9, 1e9, 0.0);
        let mut model = Model::new(p, law, 0.7);
        let mut solver = Solver::new(0.5, crate::dem::timestep::TimeStep::Auto { safety: 0.8 });
        solver.prepare(&mut model);
        assert_eq!(model.coordination()[3], 0);
        let (end, grown) = enlarge_floaters(&mut model, &mut solver, 1, 1e5, 1.0);
        assert_eq!(grown, 1);
        let soddy = 2.0 / h - 1.0;
        let r = model.particles.radius[3];
        assert!(r > soddy && r < soddy * (1.0 + 1e-3), "{r} vs {soddy}");
        assert_eq!(model.coordination()[3], 3, "{end:?}");
        assert!(end.converged);
    }
}
