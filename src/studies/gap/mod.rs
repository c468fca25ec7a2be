//! The sim-to-real gap: where a calibrated simulation departs from laboratory data, which
//! effect the model leaves out explains it, and how far the gap shrinks once that effect is in.
//!
//! **Observables.** A laboratory programme (UCS test, Brazilian test, one confined test) is
//! reduced to the observables of `OBSERVABLES`, each tied to the loading stage (or the region)
//! it speaks for. Apart from the two the model is calibrated on (UCS and E), every one is a
//! ratio — CI/UCS, σt/UCS, the confinement gain (σ1 − UCS)/σ3 at the lab's σ3/UCS, the
//! stress–strain curve in normalised strain ε·E/UCS, crack fractions. The reason: a bonded-disk
//! model's two calibration knobs (all stiffnesses × a, all bond strengths × b) leave those ratios
//! unchanged — at a fixed packing, scaling the stiffnesses scales every strain at a given stress
//! and nothing else, and scaling the strengths scales every stress at which something breaks.
//! So (i) a gap in a ratio cannot be re-calibrated away (it is structural; the report checks
//! this with two runs at perturbed knobs), and (ii) re-calibrating a model with an effect added
//! needs no new runs: its ratios are what they are, and its UCS and E are put on the lab's by
//! the knobs. Both are checked: `sensitivity` in the report, and the winner is re-run
//! re-calibrated to show its gap after.
//!
//! **Noise.** Each observable's residual is z = (sim − lab)/√(σ_lab² + σ_sim²·(1 + 1/n)): the
//! lab's uncertainty (given, or the documented default), and the model's own seed-to-seed spread
//! σ_sim over n seeds (a lab specimen is one realisation of the rock, as one seed is of the
//! model; the mean of n seeds adds σ_sim²/n). The curve stages are medians over specimens and
//! seeds, not means (their spread has a long tail), with the variance of a median. A residual is
//! beyond noise when |z| exceeds `Thresholds::z_significant` corrected for the number of
//! residuals judged together (`family_z`: 2.5 for one observable is 3.3 for fourteen).
//!
//! **Attribution.** Each effect of the library has been run at three strengths; the observables
//! are interpolated piecewise-linearly in the effect's strength (between the base and the grid),
//! and the strength that minimises χ² = Σ z² over the held-out observables is taken. How much
//! fitting fits of pure noise is not left to rules of thumb: the record's own uncertainties are
//! used to simulate a thousand records without an effect (the model's specimens scattering
//! together as the library's runs do, plus the lab's noise). Each effect's penalty is twice
//! what its fit takes off χ² on them on average — its effective number of parameters, as in
//! Akaike's 2 per parameter, which it equals for a parameter free to move the fit either way —
//! and candidates are ranked by χ² + penalty (the base: none). The winner is named only if it
//! undercuts the base by more than the best effect does on all but `Thresholds::false_alarm`
//! of those records — a parametric-bootstrap likelihood-ratio test. It must also
//! leave nothing beyond noise (no residual, and its χ² within the χ²(k − 1) quantile). It is
//! named even when no single residual was beyond noise (several small shifts, each in the
//! direction the effect predicts, are evidence together). Otherwise a record beyond noise — one
//! residual, or the base's χ² beyond the χ²(k) quantile at the same significance — is
//! "unexplained", and one within noise has "no significant gap". Confidence is the winner's
//! Akaike weight exp(−score/2)/Σ exp(−score/2) among all candidates.

pub mod report;
pub mod study;

use crate::io::lab::{sd_of, LabRecord, MapCrack};
use crate::lab_test::measurement::slope;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Observable name → value.
pub type Observables = BTreeMap<String, f64>;

/// An observable: its name, the loading stage or region it speaks for, and what it is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Observable {
    pub name: &'static str,
    pub stage: &'static str,
    pub what: &'static str,
}

/// Every observable the diagnosis knows, in report order.
pub const OBSERVABLES: &[Observable] = &[
    Observable {
        name: "ucs_mpa",
        stage: "peak",
        what: "uniaxial compressive strength, MPa",
    },
    Observable {
        name: "young_gpa",
        stage: "linear elastic",
        what: "Young's modulus (tangent at 50 % UCS), GPa",
    },
    Observable {
        name: "poisson",
        stage: "linear elastic",
        what: "Poisson's ratio at 40–60 % UCS",
    },
    Observable {
        name: "curve_closure",
        stage: "crack closure",
        what: "extra normalised strain ε·E/UCS from 2 % to 30 % of UCS (the toe)",
    },
    Observable {
        name: "curve_linear",
        stage: "linear elastic",
        what: "extra normalised strain from 30 % to 50 % of UCS",
    },
    Observable {
        name: "curve_stable",
        stage: "stable crack growth",
        what: "extra normalised strain from 50 % to 80 % of UCS",
    },
    Observable {
        name: "curve_unstable",
        stage: "unstable crack growth",
        what: "extra normalised strain from 80 % of UCS to the peak",
    },
    Observable {
        name: "curve_post_peak",
        stage: "post-peak",
        what: "normalised strain from the peak to 70 % of it after the peak",
    },
    Observable {
        name: "ci_ratio",
        stage: "stable crack growth",
        what: "crack-initiation stress / UCS",
    },
    Observable {
        name: "cd_ratio",
        stage: "unstable crack growth",
        what: "crack-damage stress / UCS",
    },
    Observable {
        name: "ae_peak_ratio",
        stage: "unstable crack growth",
        what: "stress at the pre-peak AE-rate maximum / UCS",
    },
    Observable {
        name: "tensile_ratio",
        stage: "tensile (Brazilian test)",
        what: "Brazilian tensile strength / UCS",
    },
    Observable {
        name: "confinement_gain",
        stage: "peak under confinement",
        what: "(σ1 − UCS)/σ3 at the lab's σ3/UCS (tan²(45° + φ/2) for Mohr–Coulomb)",
    },
    Observable {
        name: "confined_poisson",
        stage: "elastic under confinement",
        what: "Poisson's ratio of the confined test while σ1 − σ3 rises from 5 % to 20 % of its peak (σ3 holds grain-boundary cracks shut)",
    },
    Observable {
        name: "cracks_near_platens",
        stage: "region: platen zones",
        what: "fraction of the cracks within 20 % of the height from a platen",
    },
    Observable {
        name: "tensile_crack_fraction",
        stage: "failure pattern",
        what: "fraction of the cracks that are tensile",
    },
    Observable {
        name: "tensile_crack_alignment",
        stage: "failure pattern",
        what: "mean cos 2α of the tensile cracks, α from the loading axis (1: all axial splits, 0: no preferred direction)",
    },
];

/// The observable called `name`.
pub fn observable(name: &str) -> Option<&'static Observable> {
    OBSERVABLES.iter().find(|o| o.name == name)
}

/// Stage bounds of the stress–strain curve as fractions of the peak: closure, linear elastic,
/// stable and unstable crack growth (typical of granite: crack closure below ~30 %, crack
/// initiation ~30–50 %, crack damage ~70–80 %; Martin & Chandler 1994).
pub const CURVE_STAGES: [(f64, f64); 4] = [(0.02, 0.3), (0.3, 0.5), (0.5, 0.8), (0.8, 1.0)];

/// The curve observables of (axial strain, stress) points: the normalised strain e = ε·E/UCS
/// (E the tangent at 40–60 % of the peak) gained in each stage beyond what the line of slope E
/// would give, and the normalised strain from the peak to 70 % of it after the peak. A curve
/// straight to the peak gives 0 in every pre-peak stage. None if the curve has no usable peak.
pub fn curve_stages(points: &[(f64, f64)]) -> Option<[f64; 5]> {
    let (peak_idx, peak) = points
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .map(|(k, p)| (k, p.1))?;
    if peak <= 0.0 || peak_idx < 5 {
        return None;
    }
    let pre = &points[..=peak_idx];
    let window: Vec<(f64, f64)> = pre
        .iter()
        .copied()
        .filter(|p| p.1 >= 0.4 * peak && p.1 <= 0.6 * peak)
        .collect();
    if window.len() < 2 {
        return None;
    }
    let young = slope(&window);
    if !(young.is_finite() && young > 0.0) {
        return None;
    }
    let e = |strain: f64| strain * young / peak;
    // Normalised strain where the pre-peak curve first reaches s·peak (interpolated).
    let strain_at = |s: f64| -> f64 {
        let target = s * peak;
        for w in pre.windows(2) {
            if w[1].1 >= target {
                let (a, b) = (w[0], w[1]);
                let f = if b.1 > a.1 {
                    ((target - a.1) / (b.1 - a.1)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                return e(a.0 + f * (b.0 - a.0));
            }
        }
        e(pre[pre.len() - 1].0)
    };
    let mut out = [0.0; 5];
    for (k, &(lo, hi)) in CURVE_STAGES.iter().enumerate() {
        out[k] = (strain_at(hi) - strain_at(lo)) - (hi - lo);
    }
    let after = points[peak_idx..]
        .iter()
        .find(|p| p.1 <= 0.7 * peak)
        .or(points.last())?;
    out[4] = e(after.0) - e(points[peak_idx].0);
    Some(out)
}

/// The crack-pattern observables of a crack map (positions as fractions of the specimen box):
/// each specimen's, averaged over the specimens that have cracks (tensile ones, for the
/// alignment), as the model's are averaged over seeds. Pooling the cracks instead would weigh a
/// specimen by its crack count, and a specimen with more cracks has fewer of them near the
/// platens: pooled, the self-test's ten-specimen records read 0.01–0.03 (a fifth to a half of
/// their standard error) lower than the mean of their specimens.
pub fn crack_observables(cracks: &[MapCrack], out: &mut Observables) {
    let mut by_specimen: std::collections::BTreeMap<u32, Vec<&MapCrack>> = Default::default();
    for c in cracks {
        by_specimen.entry(c.specimen).or_default().push(c);
    }
    if by_specimen.is_empty() {
        return;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mut near, mut tensile_share, mut alignment) = (Vec::new(), Vec::new(), Vec::new());
    for cracks in by_specimen.values() {
        let n = cracks.len() as f64;
        near.push(cracks.iter().filter(|c| c.y < 0.2 || c.y > 0.8).count() as f64 / n);
        let tensile: Vec<&&MapCrack> = cracks.iter().filter(|c| c.tensile).collect();
        tensile_share.push(tensile.len() as f64 / n);
        if !tensile.is_empty() {
            // α = angle_deg − 90° (the loading axis is vertical); cos 2α is the 2D orientation
            // order of undirected segments.
            let order = tensile
                .iter()
                .map(|c| (2.0 * (c.angle_deg - 90.0).to_radians()).cos())
                .sum::<f64>();
            alignment.push(order / tensile.len() as f64);
        }
    }
    out.insert("cracks_near_platens".into(), mean(&near));
    out.insert("tensile_crack_fraction".into(), mean(&tensile_share));
    if !alignment.is_empty() {
        out.insert("tensile_crack_alignment".into(), mean(&alignment));
    }
}

/// Whether an observable is taken as a median over specimens (and seeds) rather than a mean:
/// the curve stages, whose spread over specimens has a long tail (now and then one specimen's
/// unstable stage is several times the others').
pub fn is_median_observable(name: &str) -> bool {
    name.starts_with("curve_")
}

/// How many specimens' worth of mean a median of `n` normal values is worth: n over the
/// variance of the median relative to the mean's (exact for n ≤ 5: 1, 1, 1.346, 1.193, 1.434;
/// π/2 beyond, its limit, which it approaches from below for odd n).
pub fn median_effective_count(n: f64) -> f64 {
    let factor = match n.round() as i64 {
        i64::MIN..=2 => 1.0,
        3 => 1.346,
        4 => 1.193,
        5 => 1.434,
        _ => std::f64::consts::FRAC_PI_2,
    };
    n.max(1.0) / factor
}

/// The median of `v` (mean of the middle two for an even count); NaN when empty.
pub fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Writes the curve observables of `points` into `out`.
pub fn curve_observables(points: &[(f64, f64)], out: &mut Observables) {
    if let Some(st) = curve_stages(points) {
        for (name, v) in [
            "curve_closure",
            "curve_linear",
            "curve_stable",
            "curve_unstable",
            "curve_post_peak",
        ]
        .iter()
        .zip(st)
        {
            out.insert(name.to_string(), v);
        }
    }
}

/// A lab record as observables: values, standard deviations (per specimen) and the number of
/// specimens each value is worth (the record's `specimens` for scalars and the crack map, which
/// holds every specimen's cracks; for the curve stages, the median over the curves, what a
/// median of that many is worth). The curves and crack map are parsed by the caller.
pub fn lab_observables(
    record: &LabRecord,
    curves: &[Vec<(f64, f64)>],
    cracks: Option<&[MapCrack]>,
) -> LabObservables {
    let mut v = Observables::new();
    let mut sd = Observables::new();
    let mut specimens = Observables::new();
    let m = record.specimens.max(1) as f64;
    let mut put = |name: &str, value: f64, s: f64| {
        v.insert(name.to_string(), value);
        sd.insert(name.to_string(), s);
        specimens.insert(name.to_string(), m);
    };
    let rel = |m: &crate::io::lab::Measured, name: &str| sd_of(m, name) / m.value;
    if let Some(u) = &record.ucs_mpa {
        put("ucs_mpa", u.value, sd_of(u, "ucs_mpa"));
    }
    if let Some(e) = &record.young_gpa {
        put("young_gpa", e.value, sd_of(e, "young_gpa"));
    }
    if let Some(p) = &record.poisson {
        put("poisson", p.value, sd_of(p, "poisson"));
    }
    if let Some(u) = &record.ucs_mpa {
        let ru = rel(u, "ucs_mpa");
        for (name, m, key) in [
            ("ci_ratio", &record.ci_mpa, "ci_mpa"),
            ("cd_ratio", &record.cd_mpa, "cd_mpa"),
            (
                "ae_peak_ratio",
                &record.ae_peak_stress_mpa,
                "ae_peak_stress_mpa",
            ),
            ("tensile_ratio", &record.tensile_mpa, "tensile_mpa"),
        ] {
            if let Some(m) = m {
                let r = m.value / u.value;
                put(name, r, r * (rel(m, key).powi(2) + ru * ru).sqrt());
            }
        }
        if let Some(c) = record.confined.first() {
            let s1 = sd_of(&c.peak_mpa, "confined_peak_mpa");
            let su = sd_of(u, "ucs_mpa");
            put(
                "confinement_gain",
                (c.peak_mpa.value - u.value) / c.sigma3_mpa,
                (s1 * s1 + su * su).sqrt() / c.sigma3_mpa,
            );
            if let Some(p) = &c.poisson {
                put("confined_poisson", p.value, sd_of(p, "confined_poisson"));
            }
        }
    }
    let mut extra = Observables::new();
    let per_curve: Vec<Observables> = curves
        .iter()
        .map(|c| {
            let mut o = Observables::new();
            curve_observables(c, &mut o);
            o
        })
        .collect();
    let mut curve_counts = Observables::new();
    for name in per_curve.iter().flat_map(|o| o.keys()) {
        if extra.contains_key(name) {
            continue;
        }
        let v: Vec<f64> = per_curve
            .iter()
            .filter_map(|o| o.get(name))
            .copied()
            .collect();
        extra.insert(name.clone(), median(&v));
        curve_counts.insert(name.clone(), median_effective_count(v.len() as f64));
    }
    if let Some(m) = cracks {
        crack_observables(m, &mut extra);
    }
    for (name, value) in &extra {
        // Curve stages and crack fractions: absolute defaults (normalised strain, fractions).
        let s = crate::io::lab::default_sd(name).0;
        let s = if name.starts_with("cracks")
            || name.ends_with("fraction")
            || name.ends_with("alignment")
        {
            0.05
        } else {
            s
        };
        put(name, *value, s);
    }
    for (name, count) in curve_counts {
        specimens.insert(name, count);
    }
    LabObservables {
        value: v,
        sd,
        specimens,
    }
}

/// A lab record's observables (see `lab_observables`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LabObservables {
    pub value: Observables,
    pub sd: Observables,
    pub specimens: Observables,
}

/// The confinement σ3/UCS of the lab's first confined test, if any.
pub fn confinement_ratio(record: &LabRecord) -> Option<f64> {
    let u = record.ucs_mpa?.value;
    record.confined.first().map(|c| c.sigma3_mpa / u)
}

/// Mean (the median for the curve stages, see `is_median_observable`) and sample standard
/// deviation of each observable over seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub mean: Observables,
    pub sd: Observables,
    pub n: usize,
}

impl Sample {
    pub fn of<O: std::borrow::Borrow<Observables>>(seeds: &[O]) -> Sample {
        let mut mean = Observables::new();
        let mut sd = Observables::new();
        let mut names: Vec<&String> = seeds.iter().flat_map(|s| s.borrow().keys()).collect();
        names.sort();
        names.dedup();
        for name in names {
            let v: Vec<f64> = seeds
                .iter()
                .filter_map(|s| s.borrow().get(name).copied())
                .filter(|v| v.is_finite())
                .collect();
            if v.is_empty() {
                continue;
            }
            let (m, s) = crate::lab_test::dfn::mean_sd(&v);
            let m = if is_median_observable(name) {
                median(&v)
            } else {
                m
            };
            mean.insert(name.clone(), m);
            sd.insert(name.clone(), if s.is_finite() { s } else { 0.0 });
        }
        Sample {
            mean,
            sd,
            n: seeds.len(),
        }
    }
}

/// One effect the base model leaves out: a scene switch with one strength parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum Effect {
    /// Pre-existing open microcracks (`effects.microcracks`): the crack-closure toe.
    Microcracks,
    /// Weibull bond strengths (`effects.weibull_modulus`): heterogeneity with a weak tail.
    WeibullBonds,
    /// Grain clusters (`effects.clusters`): interlocked multi-disk grains.
    GrainClusters,
    /// Friction between specimen and platens (`material.platen_friction`): end restraint.
    PlatenFriction,
    /// A faster loading (`loading.platen_velocity_m_s` × factor): rate effects.
    LoadingRate,
    /// Coarser or finer grains (`specimen.r_min_m` × factor): resolution.
    Resolution,
    /// Rolling resistance between grains (`effects.rolling_resistance`): grain interlock.
    RollingResistance,
}

impl Effect {
    pub const ALL: [Effect; 7] = [
        Effect::Microcracks,
        Effect::WeibullBonds,
        Effect::GrainClusters,
        Effect::PlatenFriction,
        Effect::LoadingRate,
        Effect::Resolution,
        Effect::RollingResistance,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Effect::Microcracks => "microcracks",
            Effect::WeibullBonds => "weibull_bonds",
            Effect::GrainClusters => "grain_clusters",
            Effect::PlatenFriction => "platen_friction",
            Effect::LoadingRate => "loading_rate",
            Effect::Resolution => "resolution",
            Effect::RollingResistance => "rolling_resistance",
        }
    }

    /// The parameter the diagnosis fits, with its unit.
    pub fn parameter(self) -> &'static str {
        match self {
            Effect::Microcracks => "fraction of grain contacts cracked (gap 0.1 % of the pair)",
            Effect::WeibullBonds => "Weibull modulus m",
            Effect::GrainClusters => "cluster radius / Rmin (bonds inside ×5)",
            Effect::PlatenFriction => "platen friction coefficient",
            Effect::LoadingRate => "platen speed factor",
            Effect::Resolution => "Rmin factor",
            Effect::RollingResistance => "rolling-resistance coefficient μr",
        }
    }

    /// Why a real rock has it and the base model does not.
    pub fn explanation(self) -> &'static str {
        match self {
            Effect::Microcracks => "real granite holds open grain-boundary cracks that close under the first load (the toe of the curve, a low early modulus, a high Poisson's ratio unconfined, where the lateral tension opens them again — but not under a confining stress that holds them shut); a freshly bonded packing has none",
            Effect::WeibullBonds => "grain-boundary strengths spread with a weak tail (Weibull), so cracking starts earlier relative to the peak than a normal distribution's few weak bonds allow",
            Effect::GrainClusters => "grains are angular and interlock; round bonded disks do not, which makes their tensile strength too high against the UCS and their friction angle too low (Potyondy & Cundall 2004)",
            Effect::PlatenFriction => "steel platens grip the specimen's ends: cones of intact rock under the platens, cracks away from them, a higher apparent strength",
            Effect::LoadingRate => "the lab loads far slower than a DEM can afford; a test that is too fast is stronger and more brittle",
            Effect::Resolution => "the model's grains are larger than the rock's, and how many grains a crack must pass matters for how it grows",
            Effect::RollingResistance => "angular grains resist rolling past each other; round disks roll freely, so a bonded-disk model once cracked has too little friction and dilation (a low friction angle, a low confinement gain) — a moment at each contact restores the interlock (Iwashita & Oda 1998)",
        }
    }

    /// The library's strengths (the base is the effect off).
    pub fn grid(self) -> [f64; 3] {
        match self {
            Effect::Microcracks => [0.03, 0.06, 0.10],
            Effect::WeibullBonds => [6.0, 3.5, 2.0],
            Effect::GrainClusters => [2.8, 3.6, 4.5],
            Effect::PlatenFriction => [0.1, 0.3, 0.6],
            Effect::LoadingRate => [3.0, 8.0, 20.0],
            Effect::Resolution => [0.75, 1.5, 2.0],
            Effect::RollingResistance => [0.1, 0.25, 0.6],
        }
    }

    /// The coordinate the library is interpolated in, with the base (effect off) at `off()`.
    pub fn axis(self, strength: f64) -> f64 {
        match self {
            Effect::WeibullBonds => 1.0 / strength,
            Effect::LoadingRate | Effect::Resolution => strength.ln(),
            _ => strength,
        }
    }

    /// The axis coordinate of the base.
    pub fn off(self) -> f64 {
        match self {
            // A Weibull modulus of ~4.5 has the base's coefficient of variation (0.25): the
            // base sits there on the 1/m axis.
            Effect::WeibullBonds => 1.0 / 4.5,
            _ => 0.0,
        }
    }

    /// The strength at an axis coordinate.
    pub fn strength_at(self, axis: f64) -> f64 {
        match self {
            Effect::WeibullBonds => 1.0 / axis,
            Effect::LoadingRate | Effect::Resolution => axis.exp(),
            _ => axis,
        }
    }

    /// The scene with the effect switched on at `strength`.
    pub fn apply(self, scene: &Scene, strength: f64) -> Scene {
        let mut s = scene.clone();
        match self {
            Effect::Microcracks => {
                s.effects.microcracks = Some(crate::scene::Microcracks {
                    fraction: strength,
                    closure_strain: 1e-3,
                })
            }
            Effect::WeibullBonds => s.effects.weibull_modulus = Some(strength),
            Effect::GrainClusters => {
                s.effects.clusters = Some(crate::scene::Clusters {
                    radius_over_r_min: strength,
                    strength_factor: 5.0,
                })
            }
            Effect::PlatenFriction => s.material.platen_friction = strength,
            Effect::LoadingRate => s.loading.platen_velocity_m_s *= strength,
            Effect::Resolution => s.specimen.r_min_m *= strength,
            Effect::RollingResistance => s.effects.rolling_resistance = Some(strength),
        }
        s
    }
}

/// One effect's library points along its axis (`Library::points`).
struct AxisPoints<'a> {
    means: Vec<(f64, &'a Observables)>,
    sds: Vec<(f64, &'a Observables)>,
}

impl AxisPoints<'_> {
    /// The axis range the points span (None below two points: nothing to fit).
    fn span(&self) -> Option<(f64, f64)> {
        (self.means.len() >= 2).then(|| (self.means[0].0, self.means[self.means.len() - 1].0))
    }
}

/// The library: the calibrated base and each effect at each grid strength, over seeds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Library {
    pub base: Sample,
    pub entries: Vec<(Effect, f64, Sample)>,
    /// Change of each observable per unit ln(stiffness knob) and per unit ln(strength knob),
    /// from one seed re-run with each knob × 1.25: how far re-calibration could move it.
    pub sensitivity: Vec<(String, f64, f64)>,
    /// Each run's departure from its configuration's mean, × √(s/(s − 1)) for s seeds (so that
    /// their spread is the seed-to-seed one), over the configurations that keep the base's
    /// particle size: samples of how the observables of one specimen scatter together.
    #[serde(default)]
    pub deviations: Vec<Observables>,
}

impl Library {
    /// The effect's points along its axis, the base among them, sorted: the means and the sds
    /// at each (what `interpolate` takes).
    fn points(&self, effect: Effect) -> AxisPoints<'_> {
        let mut points = vec![(effect.off(), &self.base)];
        for (e, strength, sample) in &self.entries {
            if *e == effect {
                points.push((effect.axis(*strength), sample));
            }
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        AxisPoints {
            means: points.iter().map(|p| (p.0, &p.1.mean)).collect(),
            sds: points.iter().map(|p| (p.0, &p.1.sd)).collect(),
        }
    }

    /// How visible `effect` at `strength` is to a record with the uncertainties of `lab`: the
    /// held-out χ² of the base against a noise-free record made with the effect (the library's
    /// interpolated means). The naming rule asks an effect to undercut the base's score by
    /// `Diagnosis::improvement_limit` after its own penalty (`Candidate::penalty`), so below
    /// their sum an effect cannot be named even without noise.
    pub fn expected_shift(
        &self,
        lab: &LabObservables,
        calibrated: &[String],
        effect: Effect,
        strength: f64,
    ) -> f64 {
        let points = self.points(effect);
        if points.span().is_none() {
            return 0.0;
        }
        let record = LabObservables {
            value: interpolate(&points.means, effect.axis(strength)),
            sd: lab.sd.clone(),
            specimens: lab.specimens.clone(),
        };
        chi2(&residuals(
            &record,
            &self.base.mean,
            &self.base.sd,
            self.base.n,
            calibrated,
            f64::INFINITY,
        ))
    }
}

/// The share of records without an effect on which the diagnosis may name one (see
/// `Thresholds::false_alarm`). Fixed, not tuned: the aim asks that no effect be named on at
/// least 80 % of no-effect records, and a self-test's tuning cases hold too few of those (3 of
/// 30) to see what a larger share costs — seed 8's tuning chose 20 %, and two of its three
/// no-effect scoring records were named something. 5 %, the conventional level, leaves room for
/// the model's own departures from the simulated null.
pub const FALSE_ALARM: f64 = 0.05;

/// Decision thresholds (|z| tuned by the self-test on cases kept apart from those it scores;
/// the false-alarm share fixed at `FALSE_ALARM`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Thresholds {
    /// |z| above which a residual is beyond noise.
    pub z_significant: f64,
    /// The share of records with no effect in them on which an effect may be named: the best
    /// effect must undercut the base by more than it does on all but this share of simulated
    /// records without an effect (`null_improvements`).
    pub false_alarm: f64,
}

impl Default for Thresholds {
    /// α is `FALSE_ALARM`; |z| 3, the conventional level (the self-tests' tuning chose 2–3.5,
    /// and was nearly indifferent to it: seed 8's tuning cases scored 70–73 % at every level).
    fn default() -> Self {
        Self {
            z_significant: 3.0,
            false_alarm: FALSE_ALARM,
        }
    }
}

/// One observable's residual.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residual {
    pub observable: String,
    pub stage: String,
    pub lab: f64,
    pub lab_sd: f64,
    pub sim: f64,
    pub sim_sd: f64,
    pub z: f64,
    pub beyond_noise: bool,
    /// For residuals beyond noise: true if moving the calibration knobs within the lab's
    /// uncertainty of UCS and E (±2 sd) cannot remove it.
    pub structural: Option<bool>,
    /// Calibrated on (not judged).
    pub calibration: bool,
}

/// A candidate explanation: the base (no effect) or an effect at its best strength.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub effect: Option<Effect>,
    pub strength: Option<f64>,
    pub chi2: f64,
    /// χ² + `penalty`.
    pub score: f64,
    /// What fitting the effect's strength earns on records without an effect (`Null`); 0 for
    /// the base.
    pub penalty: f64,
    pub weight: f64,
    pub residuals: Vec<Residual>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Verdict {
    NoSignificantGap,
    Effect { effect: Effect, strength: f64 },
    Unexplained,
}

impl Verdict {
    pub fn label(&self) -> String {
        match self {
            Verdict::NoSignificantGap => "no significant gap".into(),
            Verdict::Effect { effect, .. } => effect.name().into(),
            Verdict::Unexplained => "unexplained".into(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    pub verdict: Verdict,
    /// Akaike weight of the verdict's candidate (the base for "no significant gap"; for
    /// "unexplained", 1 − the best effect's weight).
    pub confidence: f64,
    pub held_out: usize,
    /// The base's held-out χ² above which the residuals together are beyond noise.
    pub chi2_limit: f64,
    /// The |z| above which one residual is beyond noise: `Thresholds::z_significant` for the
    /// whole family of held-out residuals (`family_z`).
    pub z_limit: f64,
    /// How far the best effect's score must undercut the base's for it to be named: the
    /// (1 − `Thresholds::false_alarm`) quantile of that improvement on simulated records
    /// without an effect (`null_improvements`), at least 0.
    pub improvement_limit: f64,
    pub before: Vec<Residual>,
    /// Candidates, best first.
    pub ranking: Vec<Candidate>,
    pub thresholds: Thresholds,
}

/// The residuals of `sim` (mean, sd over `n` seeds) against `lab`; those past `z_limit` are
/// beyond noise.
pub(crate) fn residuals(
    lab: &LabObservables,
    sim: &Observables,
    sim_sd: &Observables,
    n: usize,
    calibrated: &[String],
    z_limit: f64,
) -> Vec<Residual> {
    let mut out = Vec::new();
    for o in OBSERVABLES {
        let (Some(&l), Some(&s)) = (lab.value.get(o.name), sim.get(o.name)) else {
            continue;
        };
        let ls = lab.sd.get(o.name).copied().unwrap_or(0.0);
        let ss = sim_sd.get(o.name).copied().unwrap_or(0.0);
        let z = (s - l) / residual_var(lab, o.name, ss, n).sqrt().max(1e-12);
        let calibration = calibrated.iter().any(|c| c == o.name);
        out.push(Residual {
            observable: o.name.into(),
            stage: o.stage.into(),
            lab: l,
            lab_sd: ls,
            sim: s,
            sim_sd: ss,
            z,
            beyond_noise: !calibration && z.abs() > z_limit,
            structural: None,
            calibration,
        });
    }
    out
}

/// The variance of a residual of `name` whose model spread is `ss` over `n` seeds: the lab's
/// and the model's spread over the lab's specimens, and the model's mean over n seeds (a median
/// counts for fewer, `median_effective_count`).
fn residual_var(lab: &LabObservables, name: &str, ss: f64, n: usize) -> f64 {
    let ls = lab.sd.get(name).copied().unwrap_or(0.0);
    let m = lab.specimens.get(name).copied().unwrap_or(1.0).max(1.0);
    (ls * ls + ss * ss) / m + ss * ss / seeds_worth(name, n)
}

/// What the model's value of `name` over `n` seeds counts for: n for a mean, less for a median.
fn seeds_worth(name: &str, n: usize) -> f64 {
    let n = n.max(1) as f64;
    if is_median_observable(name) {
        median_effective_count(n)
    } else {
        n
    }
}

/// The |z| one of `k` residuals must pass for the record to be beyond noise at the level that
/// |z| > `z` sets for a single residual (Šidák: the chance that any of k independent normal
/// residuals passes it is the two-sided tail of `z`). With 14 held-out observables, 2.5
/// becomes 3.32: otherwise one residual of a correct model in six would pass 2.5 by chance.
pub fn family_z(z: f64, k: usize) -> f64 {
    let tail = |x: f64| libm::erfc(x / std::f64::consts::SQRT_2);
    let p1 = tail(z);
    let pk = -libm::expm1(libm::log1p(-p1) / k.max(1) as f64);
    let (mut lo, mut hi) = (0.0, 40.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if tail(mid) > pk {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The χ² of `k` degrees of freedom exceeded with the one-sided normal tail probability of
/// `z` (Wilson–Hilferty: χ²/k is nearly normal in its cube root; within 2 % of the exact
/// quantile for k ≥ 3 at z ≤ 4).
pub fn chi2_quantile(k: usize, z: f64) -> f64 {
    let k = k.max(1) as f64;
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

pub(crate) fn chi2(r: &[Residual]) -> f64 {
    r.iter().filter(|r| !r.calibration).map(|r| r.z * r.z).sum()
}

/// Linear interpolation of the observables at `x` between points (axis, observables) sorted
/// by axis; clamped to the ends.
fn interpolate(points: &[(f64, &Observables)], x: f64) -> Observables {
    let mut out = Observables::new();
    let k = points
        .windows(2)
        .position(|w| x <= w[1].0)
        .unwrap_or(points.len().saturating_sub(2));
    let (a, b) = (points[k], points[(k + 1).min(points.len() - 1)]);
    let f = if b.0 > a.0 {
        ((x - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    for (name, va) in a.1 {
        if let Some(vb) = b.1.get(name) {
            out.insert(name.clone(), va + f * (vb - va));
        }
    }
    out
}

/// Strengths tried along each effect's axis, between the base and the strongest grid point.
const FIT_STEPS: usize = 60;

/// Simulated no-effect records behind `Diagnosis::improvement_limit`.
pub const NULL_RECORDS: usize = 1000;

/// The library laid out for fitting records with the uncertainties of one lab record: the
/// held-out observables (name, the base's mean, the residual variance), and along each effect's
/// axis its interpolated means and variances of them.
struct Profiles {
    held: Vec<(&'static str, f64, f64)>,
    lines: Vec<Line>,
}

struct Line {
    effect: Effect,
    x: Vec<f64>,
    mean: Vec<Vec<f64>>,
    var: Vec<Vec<f64>>,
}

impl Profiles {
    fn new(lab: &LabObservables, calibrated: &[String], library: &Library) -> Profiles {
        let base = &library.base;
        let held: Vec<(&'static str, f64, f64)> = OBSERVABLES
            .iter()
            .filter(|o| lab.value.contains_key(o.name) && !calibrated.iter().any(|c| c == o.name))
            .filter_map(|o| {
                let m = *base.mean.get(o.name)?;
                let ss = base.sd.get(o.name).copied().unwrap_or(0.0);
                Some((o.name, m, residual_var(lab, o.name, ss, base.n)))
            })
            .collect();
        let mut lines = Vec::new();
        for effect in Effect::ALL {
            let points = library.points(effect);
            let Some((lo, hi)) = points.span() else {
                continue;
            };
            let mut line = Line {
                effect,
                x: Vec::new(),
                mean: Vec::new(),
                var: Vec::new(),
            };
            for k in 0..=FIT_STEPS {
                let x = lo + (hi - lo) * k as f64 / FIT_STEPS as f64;
                let (m, sd) = (interpolate(&points.means, x), interpolate(&points.sds, x));
                line.x.push(x);
                line.mean.push(
                    held.iter()
                        .map(|h| m.get(h.0).copied().unwrap_or(h.1))
                        .collect(),
                );
                line.var.push(
                    held.iter()
                        .map(|h| {
                            residual_var(lab, h.0, sd.get(h.0).copied().unwrap_or(0.0), base.n)
                        })
                        .collect(),
                );
            }
            lines.push(line);
        }
        Profiles { held, lines }
    }

    fn base_chi2(&self, y: &[f64]) -> f64 {
        self.held
            .iter()
            .zip(y)
            .map(|(h, y)| (h.1 - y).powi(2) / h.2.max(1e-300))
            .sum()
    }

    /// The point of `line` with the least χ² against `y`, and that χ².
    fn best(line: &Line, y: &[f64]) -> (usize, f64) {
        let mut best = (0, f64::INFINITY);
        for (k, (m, v)) in line.mean.iter().zip(&line.var).enumerate() {
            let c: f64 = m
                .iter()
                .zip(v)
                .zip(y)
                .map(|((m, v), y)| (m - y).powi(2) / v.max(1e-300))
                .sum();
            if c < best.1 {
                best = (k, c);
            }
        }
        best
    }

    /// How far each line undercuts the base's χ² on `y` at its best point.
    fn reductions(&self, y: &[f64]) -> Vec<f64> {
        let base = self.base_chi2(y);
        self.lines
            .iter()
            .map(|l| base - Self::best(l, y).1)
            .collect()
    }
}

/// What the simulated no-effect records say: how far the best effect undercuts the base on
/// each, its penalty paid (sorted), and each effect's penalty.
struct Null {
    improvements: Vec<f64>,
    /// Per line of `Profiles`: 2 × its mean reduction of χ² on records without an effect — its
    /// effective number of parameters, doubled as Akaike's penalty is (for one parameter that
    /// moves the fit freely it is 2, for one that can only move it one way 1, for a line whose
    /// points carry noise of their own more).
    penalties: Vec<f64>,
}

/// The best effect's improvement over the base on `NULL_RECORDS` simulated records without an
/// effect, sorted. This is how much the library's effects fit of pure noise: one parameter
/// each, seven effects, library points that carry seed noise of their own (a new resolution is
/// a new packing), and specimens whose observables scatter together (a strong packing has a
/// low σt/UCS and a high confinement gain at once). A record is the base's means plus the
/// model's scatter over the record's specimens and over the base's seeds — sums of the
/// library's own departures (`Library::deviations`, in units of the pooled σ_model), so they
/// scatter together and with the tails the model's specimens have — plus the lab's measurement
/// noise, each scaled to its share of the residual variance. Without deviations the model's
/// scatter is drawn independent normal. Blind seed 2000 showed why the units matter: drawn at
/// unit variance, the simulated records scattered as the pooled σ says, and 3 of its 6 no-effect
/// records were named an effect; the runs' own departures are up to 1.8 × wider in the
/// heavy-tailed observables (σt/UCS, CI/UCS), and with them 1 of the 6 is (docs/gap-selftest.md).
/// Deterministic: a fixed stream.
fn null_improvements(profiles: &Profiles, lab: &LabObservables, library: &Library) -> Null {
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, StandardNormal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x6E55_0F9A);
    let base = &library.base;
    // Per held-out observable: the sds of the model's share over specimens, of its share over
    // the base's seeds, and of the lab's share.
    let shares: Vec<(f64, f64, f64)> = profiles
        .held
        .iter()
        .map(|h| {
            let ss = base.sd.get(h.0).copied().unwrap_or(0.0);
            let ls = lab.sd.get(h.0).copied().unwrap_or(0.0);
            let m = lab.specimens.get(h.0).copied().unwrap_or(1.0).max(1.0);
            let n = seeds_worth(h.0, base.n);
            (ss / m.sqrt(), ss / n.sqrt(), ls / m.sqrt())
        })
        .collect();
    // The deviations, kept where they have every held-out observable.
    let pool: Vec<Vec<f64>> = library
        .deviations
        .iter()
        .filter_map(|d| {
            profiles
                .held
                .iter()
                .map(|h| d.get(h.0).copied().filter(|v| v.is_finite()))
                .collect()
        })
        .collect();
    // In units of the pooled σ_model, not of the deviations' own rms: the pooled σ is a median
    // of configuration variances, which a heavy-tailed observable's rare outlying runs pass by,
    // and the simulated records must scatter as real ones do, tails and all.
    let scale: Vec<f64> = profiles
        .held
        .iter()
        .map(|h| match base.sd.get(h.0).copied().unwrap_or(0.0) {
            s if s > 0.0 => 1.0 / s,
            _ => 0.0,
        })
        .collect();
    // A draw of the model's scatter in units of σ_model: the mean of `k` pooled deviations × √k
    // (the runs' own variance over σ_model²; the normal stand-in has unit variance).
    let k = 5;
    let scatter = |rng: &mut rand_chacha::ChaCha8Rng, out: &mut Vec<f64>| {
        out.clear();
        if pool.len() < 10 {
            out.extend((0..scale.len()).map(|_| -> f64 { StandardNormal.sample(&mut *rng) }));
            return;
        }
        out.resize(scale.len(), 0.0);
        for _ in 0..k {
            let d = &pool[rng.random_range(0..pool.len())];
            for (o, (d, s)) in out.iter_mut().zip(d.iter().zip(&scale)) {
                *o += d * s / (k as f64).sqrt();
            }
        }
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut y = vec![0.0; profiles.held.len()];
    let reductions: Vec<Vec<f64>> = (0..NULL_RECORDS)
        .map(|_| {
            scatter(&mut rng, &mut a);
            scatter(&mut rng, &mut b);
            for (i, (y, h)) in y.iter_mut().zip(&profiles.held).enumerate() {
                let g: f64 = StandardNormal.sample(&mut rng);
                let (sm, sn, sl) = shares[i];
                *y = h.1 + sm * a[i] + sn * b[i] + sl * g;
            }
            profiles.reductions(&y)
        })
        .collect();
    let penalties: Vec<f64> = (0..profiles.lines.len())
        .map(|l| 2.0 * reductions.iter().map(|r| r[l]).sum::<f64>() / NULL_RECORDS as f64)
        .collect();
    let mut improvements: Vec<f64> = reductions
        .iter()
        .map(|r| {
            r.iter()
                .zip(&penalties)
                .map(|(r, p)| r - p)
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    improvements.sort_by(f64::total_cmp);
    Null {
        improvements,
        penalties,
    }
}

/// The diagnosis of lab observables (with their sds) against the library.
pub fn diagnose(
    lab: &LabObservables,
    calibrated: &[String],
    library: &Library,
    t: &Thresholds,
) -> Diagnosis {
    // The calibrated model matches UCS and E by construction: its calibration observables are
    // the lab's (the knobs put them there), everything else is the model's own.
    let on_lab = |m: &Observables| {
        let mut m = m.clone();
        for c in calibrated {
            if let Some(v) = lab.value.get(c) {
                m.insert(c.clone(), *v);
            }
        }
        m
    };
    let base = &library.base;
    // The base as it is: its calibration rows show how close the calibration came (they are
    // not judged); every other row is the same with or without `on_lab`.
    // The held-out observables (`Profiles::held`): those both sides have, less the calibration
    // ones (the rows of `residuals` that are judged).
    let profiles = Profiles::new(lab, calibrated, library);
    let held_out = profiles.held.len();
    let z_limit = family_z(t.z_significant, held_out);
    let mut before = residuals(lab, &base.mean, &base.sd, base.n, calibrated, z_limit);
    // Structural or tuning: the knobs may move within ±2 sd of the lab's E and UCS.
    let span = |name: &str| {
        lab.value
            .get(name)
            .zip(lab.sd.get(name))
            .map(|(v, s)| 2.0 * s / v)
            .unwrap_or(0.0)
    };
    let (span_a, span_b) = (span("young_gpa"), span("ucs_mpa"));
    for r in before.iter_mut().filter(|r| r.beyond_noise) {
        let reach = library
            .sensitivity
            .iter()
            .find(|s| s.0 == r.observable)
            .map(|s| s.1.abs() * span_a + s.2.abs() * span_b)
            .unwrap_or(0.0);
        r.structural = Some((r.sim - r.lab).abs() > reach);
    }
    debug_assert_eq!(held_out, before.iter().filter(|r| !r.calibration).count());
    let mut ranking = vec![Candidate {
        effect: None,
        strength: None,
        chi2: chi2(&before),
        score: chi2(&before),
        penalty: 0.0,
        weight: 0.0,
        residuals: before.clone(),
    }];
    let y: Vec<f64> = profiles.held.iter().map(|h| lab.value[h.0]).collect();
    let null = null_improvements(&profiles, lab, library);
    for (line, penalty) in profiles.lines.iter().zip(&null.penalties) {
        let points = library.points(line.effect);
        let x = line.x[Profiles::best(line, &y).0];
        let m = on_lab(&interpolate(&points.means, x));
        let r = residuals(
            lab,
            &m,
            &interpolate(&points.sds, x),
            base.n,
            calibrated,
            z_limit,
        );
        let c = chi2(&r);
        ranking.push(Candidate {
            effect: Some(line.effect),
            strength: Some(line.effect.strength_at(x)),
            chi2: c,
            score: c + penalty,
            penalty: *penalty,
            weight: 0.0,
            residuals: r,
        });
    }
    let null = &null.improvements;
    let improvement_limit =
        null[((1.0 - t.false_alarm) * null.len() as f64).ceil() as usize - 1].max(0.0);
    let min_score = ranking
        .iter()
        .map(|c| c.score)
        .fold(f64::INFINITY, f64::min);
    let total: f64 = ranking
        .iter()
        .map(|c| (-(c.score - min_score) / 2.0).exp())
        .sum();
    for c in &mut ranking {
        c.weight = (-(c.score - min_score) / 2.0).exp() / total;
    }
    ranking.sort_by(|a, b| a.score.total_cmp(&b.score));
    let base_c = ranking
        .iter()
        .find(|c| c.effect.is_none())
        .cloned()
        .unwrap();
    let best_effect = ranking.iter().find(|c| c.effect.is_some()).cloned();
    // A gap: one residual beyond noise, or all of them together (the base's χ² beyond its
    // quantile at the same significance as |z| > z_significant).
    let chi2_limit = chi2_quantile(held_out, t.z_significant);
    let any_gap = before.iter().any(|r| r.beyond_noise) || base_c.chi2 > chi2_limit;
    // What the winner may leave: χ² of k − 1 degrees of freedom (one parameter fitted).
    let fit_limit = chi2_quantile(held_out.saturating_sub(1), t.z_significant);
    let (verdict, confidence) = match best_effect {
        // An effect explains the record far better than the base and leaves nothing beyond
        // noise, one residual at a time or all together: named, even where no single residual
        // was beyond noise on its own.
        Some(b)
            if base_c.score - b.score > improvement_limit
                && !b.residuals.iter().any(|r| r.beyond_noise)
                && b.chi2 <= fit_limit =>
        {
            (
                Verdict::Effect {
                    effect: b.effect.unwrap(),
                    strength: b.strength.unwrap(),
                },
                b.weight,
            )
        }
        _ if !any_gap => (Verdict::NoSignificantGap, base_c.weight),
        Some(b) => (Verdict::Unexplained, 1.0 - b.weight),
        None => (Verdict::Unexplained, 1.0),
    };
    Diagnosis {
        verdict,
        confidence,
        held_out,
        chi2_limit,
        z_limit,
        improvement_limit,
        before,
        ranking,
        thresholds: *t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight line to the peak has no extra strain in any stage; a toe (a softer start)
    /// shows in the closure stage only.
    #[test]
    fn curve_stages_see_a_toe_and_nothing_on_a_line() {
        let e = 10e9;
        let line: Vec<(f64, f64)> = (0..=100)
            .map(|k| (k as f64 * 1e-4, e * k as f64 * 1e-4))
            .chain((1..30).map(|k| (0.01 + k as f64 * 1e-4, 100e6 - k as f64 * 2e6)))
            .collect();
        let st = curve_stages(&line).unwrap();
        for v in &st[..4] {
            assert!(v.abs() < 0.02, "{st:?}");
        }
        // Post-peak: 70 % reached after 15 rows of 1e-4 strain: 15e-4 · E / UCS = 0.15.
        assert!((st[4] - 0.15).abs() < 0.011, "{st:?}");
        // A toe: an extra 0.1 % strain taken up as 1e-3·(1 − e^(−σ/5 MPa)). Between 2 % and 30 %
        // of the 100 MPa peak it adds 1e-3·(e^(−0.4) − e^(−6)) of strain, ×E/UCS = 100 in
        // normalised strain: 0.0668 (rows are 1 MPa apart: interpolation within 0.003).
        let toe: Vec<(f64, f64)> = line
            .iter()
            .map(|&(s, sigma)| (s + 1e-3 * (1.0 - (-sigma / 5e6).exp()), sigma))
            .collect();
        let st = curve_stages(&toe).unwrap();
        let exact = 100.0 * 1e-3 * ((-0.4f64).exp() - (-6.0f64).exp());
        assert!((st[0] - exact).abs() < 0.003, "{st:?} against {exact}");
        assert!(st[1].abs() < 0.01 && st[2].abs() < 0.01, "{st:?}");
    }

    /// Against tabulated χ² quantiles at p = 0.001 (z = 3.0902): 16.266 (k = 3), 29.588
    /// (k = 10), 59.703 (k = 30).
    #[test]
    fn chi2_quantile_matches_the_tables() {
        for (k, exact, tol) in [(3, 16.266, 0.02), (10, 29.588, 0.01), (30, 59.703, 0.005)] {
            let q = chi2_quantile(k, 3.0902);
            assert!(
                (q / exact - 1.0).abs() < tol,
                "k = {k}: {q} against {exact}"
            );
        }
    }

    /// Šidák's correction against its closed form: for one residual it is the identity; for
    /// ten at a family-wise 5 % the per-residual level is 1 − 0.95^(1/10) = 0.005116, whose
    /// two-sided normal quantile is 2.7996 (tables).
    #[test]
    fn family_z_is_sidaks_correction() {
        assert!((family_z(2.5, 1) - 2.5).abs() < 1e-9);
        assert!((family_z(1.959964, 10) - 2.7996).abs() < 1e-3);
        assert!(family_z(2.5, 14) > 3.3 && family_z(2.5, 14) < 3.35);
    }

    /// The median's worth against the exact small-sample variances of the normal median, and
    /// the median itself.
    #[test]
    fn medians_and_what_they_are_worth() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert_eq!(median_effective_count(1.0), 1.0);
        assert_eq!(median_effective_count(2.0), 2.0);
        assert!((median_effective_count(5.0) - 5.0 / 1.434).abs() < 1e-12);
        assert!((median_effective_count(101.0) - 101.0 / std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    /// Five curves, one with a long unstable stage: the record's stages are the median's (the
    /// odd curve does not move them) and count for 5/1.434 specimens; scalars count for 5.
    #[test]
    fn several_curves_give_median_stages() {
        let e = 10e9;
        let curve = |extra: f64| -> Vec<(f64, f64)> {
            let mut c: Vec<(f64, f64)> = (0..=80)
                .map(|k| (k as f64 * 1e-4, e * k as f64 * 1e-4))
                .collect();
            // From 80 % to the peak at 100 MPa: the line's strain plus `extra`.
            for k in 1..=20 {
                let f = k as f64 / 20.0;
                c.push((0.008 + f * (0.002 + extra), 80e6 + f * 20e6));
            }
            c.extend((1..30).map(|k| (0.01 + extra + k as f64 * 1e-4, 100e6 - k as f64 * 2e6)));
            c
        };
        let curves = vec![curve(0.0), curve(0.0), curve(3e-3), curve(0.0), curve(0.0)];
        let record = LabRecord::from_ron_str(
            "LabRecord(version: 1, specimens: 5, ucs_mpa: Some((value: 100.0)))",
            "r.ron",
        )
        .unwrap();
        let lab = lab_observables(&record, &curves, None);
        let unstable = lab.value["curve_unstable"];
        assert!(unstable.abs() < 0.02, "{unstable}");
        assert!((lab.specimens["curve_unstable"] - 5.0 / 1.434).abs() < 1e-12);
        assert_eq!(lab.specimens["ucs_mpa"], 5.0);
        // One curve alone (the odd one) shows its 3e-3·E/UCS = 0.3 of extra strain.
        let lab = lab_observables(&record, &curves[2..3], None);
        assert!((lab.value["curve_unstable"] - 0.3).abs() < 0.02);
        assert_eq!(lab.specimens["curve_unstable"], 1.0);
    }

    /// A confined test's peak becomes the confinement gain, and its Poisson's ratio the
    /// observable `confined_poisson` with the default sd 0.03 unless the record gives one.
    #[test]
    fn a_confined_test_gives_its_gain_and_poisson_ratio() {
        let record = LabRecord::from_ron_str(
            "LabRecord(version: 1, specimens: 4, ucs_mpa: Some((value: 100.0)), confined: [(sigma3_mpa: 10.0, peak_mpa: (value: 140.0), poisson: Some((value: 0.21)))])",
            "r.ron",
        )
        .unwrap();
        let lab = lab_observables(&record, &[], None);
        assert!((lab.value["confinement_gain"] - 4.0).abs() < 1e-12);
        assert_eq!(lab.value["confined_poisson"], 0.21);
        assert_eq!(lab.sd["confined_poisson"], 0.03);
        assert_eq!(lab.specimens["confined_poisson"], 4.0);
        assert!(observable("confined_poisson").is_some());
    }

    /// Pattern observables are each specimen's, averaged: one specimen with its single crack
    /// at a platen and one with one of four there read (1 + 1/4)/2 = 0.625 near the platens
    /// (pooled they would read 2/5), the tensile share (1 + 1/2)/2 and the alignment (1 + 0)/2
    /// likewise; one specimen's map reads as before.
    #[test]
    fn crack_observables_average_over_specimens() {
        let crack = |y: f64, angle_deg: f64, tensile: bool, specimen: u32| MapCrack {
            x: 0.5,
            y,
            angle_deg,
            tensile,
            specimen,
        };
        let map = [
            crack(0.9, 90.0, true, 0),
            crack(0.1, 90.0, true, 1),
            crack(0.5, 45.0, true, 1),
            crack(0.5, 0.0, false, 1),
            crack(0.5, 0.0, false, 1),
        ];
        let mut o = Observables::new();
        crack_observables(&map, &mut o);
        assert!((o["cracks_near_platens"] - 0.625).abs() < 1e-12);
        assert!((o["tensile_crack_fraction"] - 0.75).abs() < 1e-12);
        assert!((o["tensile_crack_alignment"] - 0.75).abs() < 1e-12);
        let mut one = Observables::new();
        crack_observables(&map[1..], &mut one);
        assert!((one["cracks_near_platens"] - 0.25).abs() < 1e-12);
        assert!((one["tensile_crack_alignment"] - 0.5).abs() < 1e-12);
    }

    /// Tensile cracks all along the load axis have alignment 1, all across it −1, at 45° 0;
    /// shear cracks do not count.
    #[test]
    fn tensile_crack_alignment_reads_the_orientation() {
        let crack = |angle_deg: f64, tensile: bool| MapCrack {
            x: 0.5,
            y: 0.5,
            angle_deg,
            tensile,
            specimen: 0,
        };
        let alignment = |cracks: &[MapCrack]| {
            let mut o = Observables::new();
            crack_observables(cracks, &mut o);
            o["tensile_crack_alignment"]
        };
        assert!((alignment(&[crack(90.0, true), crack(0.0, false)]) - 1.0).abs() < 1e-12);
        assert!((alignment(&[crack(0.0, true), crack(179.9, true)]) + 1.0).abs() < 1e-4);
        assert!(alignment(&[crack(45.0, true), crack(135.0, true)]).abs() < 1e-12);
    }

    /// A library with one effect that moves one observable one way: on a record without an
    /// effect its best fit removes that residual when it lies on the effect's side, so it takes
    /// z² off χ² for z below 0 and nothing otherwise — on average 1/2, so its penalty is 1 (half
    /// Akaike's: it can move the fit one way only). The improvement is z² − 1 or −1, and the
    /// limit at a false-alarm share α is Φ⁻¹(α)² − 1: 1.706 at 5 %, 3.218 at 2 %. Tolerances:
    /// 1000 simulated records estimate the mean to ±0.07 (one sd of the penalty), so 0.25, and
    /// the quantile to ±0.22, so 0.6.
    #[test]
    fn improvement_limit_is_the_no_effect_quantile() {
        for (alpha, exact) in [(0.05, 1.706), (0.02, 3.218)] {
            let d = one_way_line_at_the_base(Vec::new(), alpha);
            assert!(
                (d.improvement_limit - exact).abs() < 0.6,
                "α = {alpha}: {} against {exact}",
                d.improvement_limit
            );
            let penalty = line_penalty(&d);
            assert!((penalty - 1.0).abs() < 0.25, "penalty {penalty}");
            assert_eq!(d.verdict, Verdict::NoSignificantGap);
        }
    }

    /// The simulated no-effect records scatter as the library's runs do, not as the pooled σ
    /// says: with departures twice σ_model in ci_ratio the only line's fit to noise grows by the
    /// ratio r of the real residual variance to the one z is measured in, so the penalty is r and
    /// the limit r × 1.706 (the one-way line of the test above: 95 % quantile of max(0, Z)² less
    /// its mean, r × (2.706 − 1)). Here r = (4·σ² + 4·σ²/3 + σ²)/(σ² + σ² + σ²/3) = 2.714 for
    /// lab and model σ alike over 3 seeds. Tolerances: the quantile of 1000 records and a pool
    /// of 40 departures, as above.
    #[test]
    fn the_null_scatters_as_the_library_runs_do() {
        let limit_and_penalty = |width: f64| {
            // 40 departures evenly spread, rms `width` × σ_model in ci_ratio and 1 × in poisson.
            let deviations = (0..40)
                .map(|k| {
                    let u = 3f64.sqrt() * (2.0 * (k as f64 + 0.5) / 40.0 - 1.0);
                    let v = 3f64.sqrt() * (2.0 * (((k * 17) % 40) as f64 + 0.5) / 40.0 - 1.0);
                    obs(&[("ci_ratio", 0.02 * width * u), ("poisson", 0.01 * v)])
                })
                .collect();
            let d = one_way_line_at_the_base(deviations, 0.05);
            let penalty = line_penalty(&d);
            (d.improvement_limit, penalty)
        };
        let (limit, penalty) = limit_and_penalty(1.0);
        assert!((limit - 1.706).abs() < 0.6, "width 1: limit {limit}");
        assert!((penalty - 1.0).abs() < 0.25, "width 1: penalty {penalty}");
        let r = (4.0 + 4.0 / 3.0 + 1.0) / (2.0 + 1.0 / 3.0);
        let (limit, penalty) = limit_and_penalty(2.0);
        assert!(
            (limit - r * 1.706).abs() < 0.35 * r * 1.706,
            "width 2: limit {limit}"
        );
        assert!((penalty - r).abs() < 0.25 * r, "width 2: penalty {penalty}");
    }

    /// The diagnosis, at false-alarm share `alpha` and |z| 3, of a record lying on the base of a
    /// library with one line (microcracks, moving ci_ratio one way only; poisson fixed), lab and
    /// model sds alike over 3 seeds, and the library departures `deviations`.
    fn one_way_line_at_the_base(deviations: Vec<Observables>, alpha: f64) -> Diagnosis {
        let sd = obs(&[("ci_ratio", 0.02), ("poisson", 0.01)]);
        let sample = |m: Observables| Sample {
            mean: m,
            sd: sd.clone(),
            n: 3,
        };
        let entries = Effect::Microcracks
            .grid()
            .iter()
            .map(|&p| {
                let shifted = obs(&[("ci_ratio", 0.8 - 10.0 * p), ("poisson", 0.2)]);
                (Effect::Microcracks, p, sample(shifted))
            })
            .collect();
        let library = Library {
            base: sample(obs(&[("ci_ratio", 0.8), ("poisson", 0.2)])),
            entries,
            sensitivity: Vec::new(),
            deviations,
        };
        let lab = LabObservables {
            value: obs(&[("ci_ratio", 0.8), ("poisson", 0.2)]),
            sd: sd.clone(),
            specimens: Observables::new(),
        };
        let t = Thresholds {
            z_significant: 3.0,
            false_alarm: alpha,
        };
        diagnose(&lab, &[], &library, &t)
    }

    /// The penalty of the diagnosis's one effect line.
    fn line_penalty(d: &Diagnosis) -> f64 {
        d.ranking
            .iter()
            .find(|c| c.effect.is_some())
            .unwrap()
            .penalty
    }

    fn obs(pairs: &[(&str, f64)]) -> Observables {
        pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
    }

    /// A synthetic library where one effect moves ci_ratio and another tensile_ratio: a lab
    /// record lying on the first's line is attributed to it at the right strength, one matching
    /// the base gets "no significant gap", and one off every line gets "unexplained".
    #[test]
    fn diagnosis_finds_the_effect_that_made_the_gap() {
        let sd = obs(&[
            ("ci_ratio", 0.02),
            ("tensile_ratio", 0.005),
            ("poisson", 0.01),
        ]);
        let base = obs(&[("ci_ratio", 0.8), ("tensile_ratio", 0.1), ("poisson", 0.2)]);
        let sample = |m: Observables| Sample {
            mean: m,
            sd: sd.clone(),
            n: 3,
        };
        let mut entries = Vec::new();
        for p in Effect::WeibullBonds.grid() {
            let x = Effect::WeibullBonds.axis(p) - Effect::WeibullBonds.off();
            entries.push((
                Effect::WeibullBonds,
                p,
                sample(obs(&[
                    ("ci_ratio", 0.8 - x),
                    ("tensile_ratio", 0.1),
                    ("poisson", 0.2),
                ])),
            ));
        }
        for p in Effect::GrainClusters.grid() {
            entries.push((
                Effect::GrainClusters,
                p,
                sample(obs(&[
                    ("ci_ratio", 0.8),
                    ("tensile_ratio", 0.1 - 0.01 * p),
                    ("poisson", 0.2),
                ])),
            ));
        }
        let library = Library {
            base: sample(base.clone()),
            entries,
            sensitivity: vec![("ci_ratio".into(), 0.0, 0.0)],
            deviations: Vec::new(),
        };
        let lab_sd = obs(&[
            ("ci_ratio", 0.02),
            ("tensile_ratio", 0.005),
            ("poisson", 0.01),
        ]);
        let lab_of = |value: Observables| LabObservables {
            value,
            sd: lab_sd.clone(),
            specimens: Observables::new(),
        };
        let t = Thresholds::default();
        // On the Weibull line at m = 2.5: ci = 0.8 − (0.4 − 0.2222).
        let lab = obs(&[
            ("ci_ratio", 0.8 - (0.4 - 1.0 / 4.5)),
            ("tensile_ratio", 0.1),
            ("poisson", 0.2),
        ]);
        let d = diagnose(&lab_of(lab), &[], &library, &t);
        match d.verdict {
            Verdict::Effect { effect, strength } => {
                assert_eq!(effect, Effect::WeibullBonds);
                assert!((strength - 2.5).abs() < 0.1, "{strength}");
            }
            v => panic!("{v:?}"),
        }
        assert!(d
            .before
            .iter()
            .any(|r| r.observable == "ci_ratio" && r.beyond_noise));
        assert_eq!(
            d.before
                .iter()
                .find(|r| r.observable == "ci_ratio")
                .unwrap()
                .structural,
            Some(true)
        );
        assert!(d.confidence > 0.5);
        let d = diagnose(&lab_of(base), &[], &library, &t);
        assert_eq!(d.verdict, Verdict::NoSignificantGap);
        let odd = obs(&[("ci_ratio", 0.8), ("tensile_ratio", 0.1), ("poisson", 0.35)]);
        let d = diagnose(&lab_of(odd), &[], &library, &t);
        assert_eq!(d.verdict, Verdict::Unexplained);
    }
}
