//! A bonded hexagonal lattice of equal disks under uniaxial compression has the modulus of the
//! lattice formula, and the platen stress equals the average stress tensor of the particles.
//!
//! For a triangular lattice of contacts with normal and shear stiffness kn, ks (contact values)
//! and disk thickness t, uniform strain is exact (every disk is a centre of symmetry, and the
//! shear-spring moments cancel over the six neighbours), and the strain energy gives the 2D Lamé
//! constants λ = √3/4·(kn − ks)/t, μ = √3/4·(kn + ks)/t, so under uniaxial stress
//! E = 4μ(λ+μ)/(λ+2μ) = 2√3·kn·(kn + ks) / ((3kn + ks)·t), and ν = (kn − ks)/(3kn + ks).
//! For kn = ks: E = √3·kn/t, ν = 0.

use glam::DVec2;
use rockdem::dem::bonds::ContactBond;
use rockdem::dem::contacts::LinearLaw;
use rockdem::dem::model::Model;
use rockdem::dem::particles::Particles;
use rockdem::dem::solver::Solver;
use rockdem::dem::timestep::TimeStep;
use rockdem::dem::walls::{Wall, WallRole};
use rockdem::lab_test::measurement::average_stress;

const R: f64 = 0.5e-3;
const COLUMNS: usize = 40;
const ROWS: usize = 46;

fn lattice(kn: f64, ks: f64) -> (Model, Vec<usize>, Vec<usize>) {
    let mut p = Particles::new(1.0, 2700.0);
    // Spacing shrunk by 1e-12 so every neighbour pair overlaps (by 1e-15 m) and gets bonded.
    let s = 1.0 - 1e-12;
    let (mut low, mut high) = (Vec::new(), Vec::new());
    for j in 0..ROWS {
        for i in 0..COLUMNS {
            let x = (2 * i + j % 2) as f64 * R * s;
            let y = j as f64 * 3f64.sqrt() * R * s;
            let k = p.push(DVec2::new(x, y), R);
            if j == ROWS / 4 {
                low.push(k);
            }
            if j == 3 * ROWS / 4 {
                high.push(k);
            }
        }
    }
    let law = LinearLaw {
        kn,
        ks,
        friction: 0.5,
        rolling: 0.0,
    };
    let mut m = Model::new(p, law, 0.7);
    let top = (ROWS - 1) as f64 * 3f64.sqrt() * R * s + R;
    let wall_law = LinearLaw {
        kn,
        ks,
        friction: 0.0,
        rolling: 0.0,
    };
    m.walls.push(Wall::new(
        WallRole::BottomPlaten,
        DVec2::new(0.0, -R),
        wall_law,
    ));
    m.walls.push(Wall::new(
        WallRole::TopPlaten,
        DVec2::new(0.0, top),
        wall_law,
    ));
    (m, low, high)
}

fn mean_y(m: &Model, rows: &[usize]) -> f64 {
    rows.iter().map(|&i| m.particles.body[i].pos.y).sum::<f64>() / rows.len() as f64
}

/// Returns (E from platen stress and gauge strain, platen stress, average-stress σyy).
fn compress(kn: f64, ks: f64) -> (f64, f64, f64) {
    let (mut m, low, high) = lattice(kn, ks);
    let mut solver = Solver::new(0.2 * R, TimeStep::Auto { safety: 0.8 });
    solver.prepare(&mut m);
    let bonds = m.bond_touching_pairs(|_, _| ContactBond {
        normal_strength_n: 1e12,
        shear_strength_n: 1e12,
    });
    assert!(bonds > 3 * COLUMNS * ROWS - 200, "only {bonds} bonds");
    let gauge0 = mean_y(&m, &high) - mean_y(&m, &low);
    let width = COLUMNS as f64 * 2.0 * R;
    // Close the top platen slowly (strain rate ~0.2/s), then hold it and let the lattice settle.
    m.walls[1].vel = DVec2::new(0.0, -0.01);
    let steps = (2.0e-6 / (0.01 * m.dt)) as usize;
    for _ in 0..steps {
        solver.step(&mut m);
    }
    m.walls[1].vel = DVec2::ZERO;
    for _ in 0..20_000 {
        solver.step(&mut m);
    }
    let stress = 0.5
        * (solver.wall_load(0).stress(m.walls[0].normal, width)
            + solver.wall_load(1).stress(m.walls[1].normal, width));
    let strain = (gauge0 - (mean_y(&m, &high) - mean_y(&m, &low))) / gauge0;
    let lo = DVec2::new(0.25 * width, mean_y(&m, &low));
    let hi = DVec2::new(0.75 * width, mean_y(&m, &high));
    let sigma = average_stress(&m, lo, hi);
    (stress / strain, stress, sigma.y_axis.y)
}

fn theory(kn: f64, ks: f64) -> f64 {
    2.0 * 3f64.sqrt() * kn * (kn + ks) / (3.0 * kn + ks)
}

/// Tolerance 2 %: the two free edges (one column in 40 each side has fewer neighbours) and the
/// residual dynamics after settling account for under 1 %.
#[test]
fn hexagonal_lattice_modulus_matches_the_lattice_formula() {
    for (kn, ks) in [(1.4e10, 1.4e10), (1.4e10, 0.56e10)] {
        let (e, _, _) = compress(kn, ks);
        let expected = theory(kn, ks);
        assert!(
            (e / expected - 1.0).abs() < 0.02,
            "kn {kn:e} ks {ks:e}: E {e:e}, lattice formula {expected:e}"
        );
    }
}

/// The platen stress and the Love–Weber average stress of the interior particles agree; the
/// interior average sees a region of 20 × 23 disks, whose boundary cut sampling makes ~1 %.
#[test]
fn platen_stress_equals_the_average_stress_tensor_in_a_lattice() {
    let (_, platen, tensor) = compress(1.4e10, 1.4e10);
    assert!(
        (tensor / platen - 1.0).abs() < 0.03,
        "platen {platen:e} Pa, tensor {tensor:e} Pa"
    );
}
