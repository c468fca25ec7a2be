//! Failure-pattern measures: where and how the cracks of a test lie, and how alike two patterns
//! are.
//!
//! - Joint fraction: the share of cracks that are joint-bond breaks.
//! - Rose: the crack-orientation histogram, 12 bins of 15° over [0°, 180°), normalised to sum 1.
//! - Density map: crack counts on a coarse grid over the specimen (4 columns, and as many rows as
//!   keep the cells square-ish), normalised to sum 1, in specimen-relative coordinates so that
//!   specimens of different size compare.
//! - Similarity S(a, b) = 1 − ½·(TV(rose_a, rose_b) + TV(map_a, map_b)), with the total-variation
//!   distance TV(p, q) = ½·Σ|p − q| ∈ [0, 1]. S = 1 for identical patterns, 0 for patterns with no
//!   orientation and no cell in common. Coarse bins make it insensitive to exactly where each crack
//!   falls: two runs of one failure mode under different seeds score high, a shear band against
//!   axial splitting or failure along a joint set scores low.

use crate::dem::bonds::CrackKind;
use glam::DVec2;
use serde::{Deserialize, Serialize};

pub const ROSE_BINS: usize = 12;
pub const MAP_COLUMNS: usize = 4;

/// One crack as the pattern measures see it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CrackMark {
    pub pos: DVec2,
    pub angle_deg: f64,
    pub kind: CrackKind,
}

/// The cracks of a test over its specimen's box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailurePattern {
    pub lo: DVec2,
    pub hi: DVec2,
    pub cracks: Vec<CrackMark>,
}

impl FailurePattern {
    pub fn joint_fraction(&self) -> f64 {
        if self.cracks.is_empty() {
            return 0.0;
        }
        self.cracks.iter().filter(|c| c.kind.on_joint()).count() as f64 / self.cracks.len() as f64
    }

    /// Normalised orientation histogram over [0°, 180°).
    pub fn rose(&self) -> Vec<f64> {
        let mut bins = vec![0.0; ROSE_BINS];
        for c in &self.cracks {
            let a = c.angle_deg.rem_euclid(180.0);
            let k = ((a / 180.0 * ROSE_BINS as f64) as usize).min(ROSE_BINS - 1);
            bins[k] += 1.0;
        }
        normalise(bins)
    }

    /// Grid of the density map: (columns, rows).
    pub fn map_shape(&self) -> (usize, usize) {
        let size = self.hi - self.lo;
        let rows =
            ((MAP_COLUMNS as f64 * size.y / size.x).round() as usize).clamp(1, 4 * MAP_COLUMNS);
        (MAP_COLUMNS, rows)
    }

    /// Normalised crack counts per cell, row-major from the bottom left.
    pub fn density_map(&self) -> Vec<f64> {
        let (nx, ny) = self.map_shape();
        let size = self.hi - self.lo;
        let mut cells = vec![0.0; nx * ny];
        for c in &self.cracks {
            let r = (c.pos - self.lo) / size;
            let x = ((r.x * nx as f64) as usize).min(nx - 1);
            let y = ((r.y * ny as f64) as usize).min(ny - 1);
            cells[y * nx + x] += 1.0;
        }
        normalise(cells)
    }
}

fn normalise(mut v: Vec<f64>) -> Vec<f64> {
    let total: f64 = v.iter().sum();
    if total > 0.0 {
        v.iter_mut().for_each(|x| *x /= total);
    }
    v
}

/// Total-variation distance between two normalised histograms of the same length.
pub fn total_variation(p: &[f64], q: &[f64]) -> f64 {
    0.5 * p.iter().zip(q).map(|(a, b)| (a - b).abs()).sum::<f64>()
}

/// Similarity of two failure patterns in [0, 1] (see the module doc).
pub fn similarity(a: &FailurePattern, b: &FailurePattern) -> f64 {
    let rose = total_variation(&a.rose(), &b.rose());
    let (ma, mb) = (a.density_map(), b.density_map());
    let map = if ma.len() == mb.len() {
        total_variation(&ma, &mb)
    } else {
        1.0
    };
    1.0 - 0.5 * (rose + map)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(points: &[(f64, f64, f64)]) -> FailurePattern {
        FailurePattern {
            lo: DVec2::ZERO,
            hi: DVec2::new(1.0, 2.0),
            cracks: points
                .iter()
                .map(|&(x, y, a)| CrackMark {
                    pos: DVec2::new(x, y),
                    angle_deg: a,
                    kind: CrackKind::Tensile,
                })
                .collect(),
        }
    }

    #[test]
    fn a_pattern_is_identical_to_itself_and_disjoint_patterns_score_zero() {
        let a = pattern(&[(0.1, 0.1, 10.0), (0.9, 1.9, 100.0)]);
        assert!((similarity(&a, &a) - 1.0).abs() < 1e-12);
        let b = pattern(&[(0.6, 0.6, 50.0), (0.4, 1.4, 140.0)]);
        assert!(similarity(&a, &b).abs() < 1e-12);
    }

    #[test]
    fn small_shifts_of_cracks_barely_change_the_score() {
        let a = pattern(&[(0.1, 0.1, 10.0), (0.3, 0.9, 80.0), (0.7, 1.6, 85.0)]);
        let b = pattern(&[(0.12, 0.11, 12.0), (0.31, 0.88, 81.0), (0.69, 1.62, 86.0)]);
        assert!(similarity(&a, &b) > 0.99);
    }
}
