//! The residual threshold |z| tuned on the tuning cases (the false-alarm share fixed).

use super::cases::*;
use crate::studies::gap::diagnosis::*;
use crate::studies::gap::library::*;
use crate::studies::gap::residuals::*;
use crate::studies::gap::*;

/// The grid the tuning shows: |z| for one observable, and the share of no-effect records an
/// effect may be named on (at most the 20 % the aim allows). Only |z| is chosen; the share is
/// `FALSE_ALARM`, the other columns are shown for comparison.
pub const TUNING_Z: [f64; 6] = [2.0, 2.5, 3.0, 3.5, 4.0, 5.0];
pub const TUNING_FALSE_ALARM: [f64; 6] = [0.2, 0.15, 0.1, 0.05, 0.02, 0.01];

/// The thresholds that score best on the tuning cases — the |z| that does, at the fixed
/// false-alarm share `FALSE_ALARM` — their accuracy there, and the accuracy of every grid point
/// (z, false-alarm share, accuracy). Thirty cases leave many ties: among the best, the one whose
/// grid neighbours score best on average (the middle of a plateau, not an edge that one case
/// more would tip), then the larger, more conservative |z|.
pub fn tune(
    cases: &[(usize, CaseKind, f64, u64, bool, LabData)],
    library: &Library,
) -> (Thresholds, f64, Vec<(f64, f64, f64)>) {
    let tuning: Vec<_> = cases.iter().filter(|c| c.4).collect();
    let labs: Vec<_> = tuning.iter().map(|c| c.5.observables()).collect();
    let accuracy = |t: &Thresholds| {
        let correct = tuning
            .iter()
            .zip(&labs)
            .filter(|((_, kind, _, _, _, data), lab)| {
                let d = diagnose(lab, &data.record.calibrate_on, library, t);
                d.verdict.label() == kind.expected()
            })
            .count();
        correct as f64 / tuning.len().max(1) as f64
    };
    let (nz, nm) = (TUNING_Z.len(), TUNING_FALSE_ALARM.len());
    let mut acc = vec![vec![0.0; nm]; nz];
    for (i, &z) in TUNING_Z.iter().enumerate() {
        for (j, &m) in TUNING_FALSE_ALARM.iter().enumerate() {
            acc[i][j] = accuracy(&Thresholds {
                z_significant: z,
                false_alarm: m,
            });
        }
    }
    let neighbours = |i: usize, j: usize| {
        let mut v = Vec::new();
        for (di, dj) in [(-1i32, 0i32), (1, 0), (0, -1), (0, 1)] {
            let (a, b) = (i as i32 + di, j as i32 + dj);
            if a >= 0 && b >= 0 && (a as usize) < nz && (b as usize) < nm {
                v.push(acc[a as usize][b as usize]);
            }
        }
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let fixed = TUNING_FALSE_ALARM
        .iter()
        .position(|&m| m == super::FALSE_ALARM)
        .expect("the fixed false-alarm share is on the grid");
    let mut best = (0, fixed);
    for i in 0..nz {
        let (bi, bj) = best;
        if (acc[i][fixed], neighbours(i, fixed)) >= (acc[bi][bj], neighbours(bi, bj)) {
            best = (i, fixed);
        }
    }
    let grid = (0..nz)
        .flat_map(|i| (0..nm).map(move |j| (i, j)))
        .map(|(i, j)| (TUNING_Z[i], TUNING_FALSE_ALARM[j], acc[i][j]))
        .collect();
    let thresholds = Thresholds {
        z_significant: TUNING_Z[best.0],
        false_alarm: TUNING_FALSE_ALARM[best.1],
    };
    (thresholds, acc[best.0][best.1], grid)
}
