//! Running the gap diagnosis: the laboratory programme on the model, the calibrated base, the
//! effect library, and the self-test on synthetic records whose effect is withheld.
//!
//! Every programme run is cached as JSON under `DIR/runs/` by name, so a killed `gap` or
//! `gap selftest` resumes without redoing finished runs (and the self-test's library is reused
//! by a later self-test in the same folder).

use super::{
    diagnose, lab_observables, Diagnosis, Effect, Library, Observables, Sample, Thresholds, Verdict,
};
use crate::io::lab::{self, LabRecord, MapCrack, Measured};
use crate::lab_test::job;
use crate::scene::{Scene, TestKind, MPA};
use crate::studies::calibrate::{calibrate, scaled, Targets};
use anyhow::{Context, Result};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How the diagnosis runs the model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GapOptions {
    /// Seeds per configuration (the model's own spread comes from them).
    pub seeds: usize,
    /// Seeds of the base and of the resolution entries; raised to `seeds` if below it
    /// (`LibrarySeeds::new`).
    #[serde(default)]
    pub base_seeds: usize,
    /// Particles per UCS specimen, about (Rmin follows); None keeps the scene's.
    pub particles: Option<usize>,
    /// Programmes run at the same time.
    pub parallel: usize,
    pub thresholds: Thresholds,
}

impl GapOptions {
    pub fn library_seeds(&self) -> LibrarySeeds {
        LibrarySeeds::new(self.seeds, self.base_seeds)
    }
}

impl Default for GapOptions {
    fn default() -> Self {
        Self {
            // 12 each: bonded packings fail chaotically, so an entry's runs hardly follow the
            // base's on the same packings, and each library point's mean carries its own seed
            // noise; seed 6 of the self-test gave 37 % top-1 with 3 seeds, 60 % with 8, 70 %
            // with 12 (README).
            seeds: 12,
            base_seeds: 12,
            particles: Some(1100),
            parallel: 2,
            thresholds: Thresholds::default(),
        }
    }
}

/// Which tests the programme holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Programme {
    pub brazilian: bool,
    /// σ3/UCS of the confined test, if one.
    pub confinement_ratio: Option<f64>,
}

/// What one programme run gives: the observables, the UCS curve (strain, Pa) and crack map.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ProgrammeRun {
    pub observables: Observables,
    pub curve: Vec<(f64, f64)>,
    pub cracks: Vec<MapCrack>,
    pub particles: usize,
    pub wall_s: f64,
    /// `run_key` of the scene and programme it ran: a cached run is reused only for the same.
    #[serde(default)]
    pub key: u64,
}

impl ProgrammeRun {
    /// Recomputes the observables derived from the stored curve and crack map, so that a run
    /// cached by a build that knew fewer of them serves a build that knows more.
    pub fn refresh_derived(&mut self) {
        super::curve_observables(&self.curve, &mut self.observables);
        super::crack_observables(&self.cracks, &mut self.observables);
    }
}

/// The observables of each run.
fn observables(runs: &[ProgrammeRun]) -> Vec<&Observables> {
    runs.iter().map(|r| &r.observables).collect()
}

/// Mean and spread of the runs' observables.
fn sample_of(runs: &[ProgrammeRun]) -> Sample {
    Sample::of(&observables(runs))
}

/// The band of the deviatoric stress, as fractions of its peak, that the confined test's
/// Poisson's ratio is read over (`confined_poisson`).
pub const CONFINED_POISSON_BAND: (f64, f64) = (0.05, 0.2);

/// What a programme run measures, in versions: a cached run of an older one lacks observables
/// that cannot be derived from what it stored (2: the confined test's Poisson's ratio).
const PROGRAMME_VERSION: u32 = 2;

/// A fingerprint of what a programme run depends on (FNV-1a over the programme version, scene
/// and programme as JSON), so that a cache entry under a reused name is never taken for a
/// different run.
pub fn run_key(scene: &Scene, p: &Programme) -> u64 {
    let text = serde_json::to_string(&(PROGRAMME_VERSION, scene, p)).expect("scenes serialise");
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The scene with about `particles` disks in its specimen (Rmin from the area, as the REV
/// study does it).
pub fn with_particles(scene: &Scene, particles: usize) -> Scene {
    let mut s = scene.clone();
    let sp = &mut s.specimen;
    sp.r_min_m = (sp.width_m * sp.height_m * (1.0 - sp.porosity)
        / (particles as f64 * std::f64::consts::PI * 1.805))
        .sqrt();
    s
}

/// The programme's Brazilian test of `scene`: a disc of the specimen's width, half the platen
/// speed, `BRAZILIAN_STOP_FRACTION`; the same seed and material.
pub fn brazilian_disc(scene: &Scene) -> Scene {
    let mut b = scene.clone();
    b.loading.test = TestKind::Brazilian;
    b.specimen.height_m = b.specimen.width_m;
    b.loading.platen_velocity_m_s *= 0.5;
    b.loading.stop_fraction = crate::scene::BRAZILIAN_STOP_FRACTION;
    b
}

/// Runs the programme on `scene`: the UCS test, then the Brazilian disc (`brazilian_disc`) and
/// the confined test at σ3 = ratio × this run's UCS, each on its own specimen of the same seed
/// and material.
pub fn run_programme(scene: &Scene, p: &Programme) -> Result<ProgrammeRun> {
    let t0 = std::time::Instant::now();
    let mut ucs_scene = scene.clone();
    ucs_scene.loading.test = TestKind::Ucs;
    let out = job::run(&ucs_scene, &mut job::Silent)?;
    let r = &out.results;
    let ucs = r.ucs;
    let mut o = Observables::new();
    o.insert("ucs_mpa".into(), ucs / MPA);
    o.insert("young_gpa".into(), r.young_tangent / 1e9);
    o.insert("poisson".into(), r.poisson);
    if let Some(v) = r.cis {
        o.insert("ci_ratio".into(), v / ucs);
    }
    if let Some(v) = r.cds {
        o.insert("cd_ratio".into(), v / ucs);
    }
    if let Some(v) = r.ae_peak_stress_pre_peak {
        o.insert("ae_peak_ratio".into(), v / ucs);
    }
    let curve: Vec<(f64, f64)> = out
        .record
        .curve
        .iter()
        .map(|c| (c.strain_axial, c.stress))
        .collect();
    super::curve_observables(&curve, &mut o);
    let pattern = crate::io::output::failure_pattern(&out);
    let size = pattern.hi - pattern.lo;
    let cracks: Vec<MapCrack> = pattern
        .cracks
        .iter()
        .filter(|c| !c.kind.on_joint())
        .map(|c| MapCrack {
            x: (c.pos.x - pattern.lo.x) / size.x,
            y: (c.pos.y - pattern.lo.y) / size.y,
            angle_deg: c.angle_deg,
            tensile: c.kind == crate::dem::bonds::CrackKind::Tensile,
            specimen: 0,
        })
        .collect();
    super::crack_observables(&cracks, &mut o);
    if p.brazilian {
        let out = job::run(&brazilian_disc(scene), &mut job::Silent)?;
        let st = crate::io::output::brazilian_tensile_strength(out.results.ucs);
        o.insert("tensile_ratio".into(), st / ucs);
    }
    if let Some(ratio) = p.confinement_ratio {
        let mut c = scene.clone();
        c.loading.test = TestKind::Biaxial;
        let s3 = ratio * ucs;
        c.loading.confining_stress_mpa = s3 / MPA;
        let out = job::run(&c, &mut job::Silent)?;
        o.insert("confinement_gain".into(), (out.results.ucs - ucs) / s3);
        let (lo, hi) = CONFINED_POISSON_BAND;
        if let Some(nu) =
            crate::lab_test::measurement::poisson_in_deviator_band(&out.record.curve, lo, hi)
        {
            o.insert("confined_poisson".into(), nu);
        }
    }
    Ok(ProgrammeRun {
        observables: o,
        curve,
        cracks,
        particles: out.specimen.model.particles.len(),
        wall_s: t0.elapsed().as_secs_f64(),
        key: run_key(scene, p),
    })
}

/// Runs named programmes in parallel, each cached in `dir/runs/NAME.json`.
pub struct Runner<'a> {
    pub dir: PathBuf,
    pub parallel: usize,
    /// Called with each finished run's name (for a progress bar).
    pub progress: &'a (dyn Fn(&str) + Sync),
}

impl Runner<'_> {
    pub fn run_all(&self, jobs: &[(String, Scene, Programme)]) -> Result<Vec<ProgrammeRun>> {
        use rayon::prelude::*;
        let runs = self.dir.join("runs");
        std::fs::create_dir_all(&runs)
            .with_context(|| format!("cannot create {}", runs.display()))?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.parallel.max(1))
            .build()?;
        pool.install(|| {
            jobs.par_iter()
                .map(|(name, scene, p)| {
                    let path = runs.join(format!("{name}.json"));
                    if let Ok(text) = std::fs::read_to_string(&path) {
                        if let Ok(mut run) = serde_json::from_str::<ProgrammeRun>(&text) {
                            if run.key == run_key(scene, p) {
                                run.refresh_derived();
                                (self.progress)(name);
                                return Ok(run);
                            }
                        }
                    }
                    let run = run_programme(scene, p).with_context(|| format!("run {name}"))?;
                    // Written whole, then renamed: a killed run leaves no half file.
                    let tmp = path.with_extension("json.partial");
                    std::fs::write(&tmp, serde_json::to_string(&run)?)?;
                    std::fs::rename(&tmp, &path)?;
                    (self.progress)(name);
                    Ok(run)
                })
                .collect()
        })
    }
}

/// The seed of seed index `k` of a configuration (the same for every configuration, so that
/// library entries differ from the base by their effect, not by their packings).
fn seed_of(base: &Scene, k: usize) -> u64 {
    base.seed.wrapping_add(k as u64)
}

/// How many seeds each library configuration runs. The base runs `base`: its mean is the level
/// every case is judged against, and its error is shared by every candidate and every record.
/// An entry that keeps the base's packings runs `seeds`, the base's first `seeds`; when that is
/// fewer than the base's, its mean is corrected toward the base's better one by how far its
/// runs follow the base's (`follow_coefficients`). A resolution entry is a new packing with no
/// partner, so it runs `base`. By default both are 12 (`GapOptions`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LibrarySeeds {
    seeds: usize,
    base: usize,
}

impl LibrarySeeds {
    /// `seeds` per paired entry, `base` (raised to `seeds` if below it) for the base and the
    /// resolution entries: the paired entries run the base's first packings, so the base needs
    /// at least as many.
    pub fn new(seeds: usize, base: usize) -> Self {
        Self {
            seeds,
            base: base.max(seeds),
        }
    }

    /// Seeds of a paired entry.
    pub fn seeds(self) -> usize {
        self.seeds
    }

    /// Seeds of the base and of the resolution entries.
    pub fn base(self) -> usize {
        self.base
    }

    /// The seeds of a configuration (None: the base).
    pub fn of(self, effect: Option<Effect>) -> usize {
        match effect {
            None | Some(Effect::Resolution) => self.base,
            Some(_) => self.seeds,
        }
    }

    /// The configurations in job order — the base, then each effect at each grid strength —
    /// with the range of their runs; the two sensitivity runs follow them.
    pub fn layout(self) -> Vec<(Option<Effect>, f64, std::ops::Range<usize>)> {
        let mut out = Vec::new();
        let mut k = 0;
        let configs = std::iter::once((None, 0.0)).chain(
            Effect::ALL
                .iter()
                .flat_map(|e| e.grid().map(move |g| (Some(*e), g))),
        );
        for (effect, strength) in configs {
            let n = self.of(effect);
            out.push((effect, strength, k..k + n));
            k += n;
        }
        out
    }

    /// Programmes the library runs, the two sensitivity runs included.
    pub fn runs(self) -> usize {
        self.layout().last().map_or(0, |c| c.2.end) + 2
    }
}

/// The library jobs: the base, each effect at each grid strength, and the two sensitivity runs.
pub fn library_jobs(
    base: &Scene,
    p: &Programme,
    seeds: LibrarySeeds,
) -> Vec<(String, Scene, Programme)> {
    let mut jobs = Vec::new();
    for (effect, strength, range) in seeds.layout() {
        for k in 0..range.len() {
            let (mut s, name) = match effect {
                None => (base.clone(), format!("base_s{k}")),
                Some(e) => (
                    e.apply(base, strength),
                    format!("{}_{strength}_s{k}", e.name()),
                ),
            };
            s.seed = seed_of(base, k);
            jobs.push((name, s, *p));
        }
    }
    let mut a = scaled(base, 1.25, 1.0);
    a.seed = seed_of(base, 0);
    jobs.push(("knob_stiffness_s0".into(), a, *p));
    let mut b = scaled(base, 1.0, 1.25);
    b.seed = seed_of(base, 0);
    jobs.push(("knob_strength_s0".into(), b, *p));
    jobs
}

/// The library from the runs of `library_jobs` (same order).
pub fn library_from(runs: &[ProgrammeRun], seeds: LibrarySeeds) -> Library {
    let layout = seeds.layout();
    let base_range = layout[0].2.clone();
    let base = sample_of(&runs[base_range.clone()]);
    // The base over the seeds its paired entries share, and how far an entry's run follows the
    // base's run on the same packing.
    let paired_range = base_range.start..base_range.start + seeds.seeds();
    let paired = sample_of(&runs[paired_range.clone()]);
    // Only needed when the paired entries run fewer seeds than the base.
    let beta = if seeds.seeds() < seeds.base() {
        follow_coefficients(runs, &layout, paired_range)
    } else {
        Observables::new()
    };
    let mut entries = Vec::new();
    for (effect, strength, range) in &layout[1..] {
        let effect = effect.expect("only the first configuration is the base");
        let mut sample = sample_of(&runs[range.clone()]);
        if range.len() < base.n {
            for (name, m) in sample.mean.iter_mut() {
                if let (Some(all), Some(same), Some(b)) =
                    (base.mean.get(name), paired.mean.get(name), beta.get(name))
                {
                    *m += b * (all - same);
                }
            }
        }
        entries.push((effect, *strength, sample));
    }
    // One noise level per observable for every candidate, from the seed-to-seed variances of
    // all the configurations: the median of each one's sample variance over the median of a
    // sample variance's distribution (σ²·χ²(s−1)/(s−1): for s = 3 seeds the median is
    // σ²·ln 2). The median, not the mean, because strong effects (Weibull m = 2, the coarsest
    // resolution) widen the spread of their own configuration and would inflate everyone's noise.
    // Median of χ²(d)/d (Wilson–Hilferty), the factor between a typical sample variance and σ².
    let median_factor = |n: usize| (1.0 - 2.0 / (9.0 * n.saturating_sub(1).max(1) as f64)).powi(3);
    let mut pooled = Observables::new();
    for name in base.mean.keys() {
        let v: Vec<f64> = std::iter::once(&base)
            .chain(entries.iter().map(|e| &e.2))
            .filter_map(|s| s.sd.get(name).map(|sd| sd * sd / median_factor(s.n)))
            .collect();
        if v.is_empty() {
            continue;
        }
        pooled.insert(name.clone(), super::median(&v).sqrt());
    }
    let mut base = base;
    base.sd = pooled.clone();
    for e in &mut entries {
        e.2.sd = pooled.clone();
    }
    let k = layout.last().map_or(0, |c| c.2.end);
    let (a, b) = (&runs[k].observables, &runs[k + 1].observables);
    let b0 = &runs[0].observables;
    let ln = 1.25f64.ln();
    let sensitivity = b0
        .iter()
        .filter_map(|(name, v0)| {
            Some((
                name.clone(),
                (a.get(name)? - v0) / ln,
                (b.get(name)? - v0) / ln,
            ))
        })
        .collect();
    Library {
        base,
        entries,
        sensitivity,
        deviations: library_deviations(runs, &layout),
    }
}

/// Per observable, the control-variate coefficient of the paired entries: the regression slope
/// of an entry's run on the base's run of the same packing, Σ(e − ē)(b − b̄)/Σ(b − b̄)², pooled
/// over every paired configuration, within [0, 1]. An entry's mean is corrected by β × (the
/// base's mean over all its seeds − over the paired ones): with β = 1 the entry's change from
/// the base is carried onto the better base mean, with β = 0 its own mean is kept. Bonded
/// packings fail chaotically (a small change of the bonds reroutes the failure path), so β is
/// well below 1 for most observables, and a fixed β = 1 would add more noise than it removes.
fn follow_coefficients(
    runs: &[ProgrammeRun],
    layout: &[(Option<Effect>, f64, std::ops::Range<usize>)],
    paired: std::ops::Range<usize>,
) -> Observables {
    let base = observables(&runs[paired.clone()]);
    let mut sums: std::collections::BTreeMap<&str, (f64, f64)> = Default::default();
    if paired.len() < 2 {
        return Observables::new();
    }
    for (effect, _, range) in layout {
        let partnered = !matches!(effect, None | Some(Effect::Resolution));
        if !partnered || range.len() != paired.len() {
            continue;
        }
        let entry = observables(&runs[range.clone()]);
        for name in base[0].keys() {
            let pairs: Option<Vec<(f64, f64)>> = entry
                .iter()
                .zip(&base)
                .map(|(e, b)| Some((*e.get(name)?, *b.get(name)?)))
                .collect();
            let Some(pairs) =
                pairs.filter(|p| p.iter().all(|(e, b)| e.is_finite() && b.is_finite()))
            else {
                continue;
            };
            let n = pairs.len() as f64;
            let (em, bm) = (
                pairs.iter().map(|p| p.0).sum::<f64>() / n,
                pairs.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let s = sums.entry(name.as_str()).or_default();
            for (e, b) in &pairs {
                s.0 += (e - em) * (b - bm);
                s.1 += (b - bm) * (b - bm);
            }
        }
    }
    sums.into_iter()
        .filter(|(_, (_, vb))| *vb > 0.0)
        .map(|(name, (c, vb))| (name.to_string(), (c / vb).clamp(0.0, 1.0)))
        .collect()
}

/// Each library run's departure from its configuration's mean × √(s/(s − 1)) for s seeds, over
/// the configurations of the base's particle size (`Library::deviations`).
fn library_deviations(
    runs: &[ProgrammeRun],
    layout: &[(Option<Effect>, f64, std::ops::Range<usize>)],
) -> Vec<Observables> {
    let mut out = Vec::new();
    for (effect, _, range) in layout {
        let s = range.len();
        if *effect == Some(Effect::Resolution) || s < 2 {
            continue;
        }
        let f = (s as f64 / (s - 1) as f64).sqrt();
        let group = observables(&runs[range.clone()]);
        for run in &group {
            let d = run
                .iter()
                .filter_map(|(name, v)| {
                    let vals: Vec<f64> =
                        group.iter().filter_map(|g| g.get(name).copied()).collect();
                    (vals.len() == s).then(|| {
                        let mean = vals.iter().sum::<f64>() / s as f64;
                        (name.clone(), (v - mean) * f)
                    })
                })
                .collect();
            out.push(d);
        }
    }
    out
}

/// A lab record with its curves and crack map, as read from files.
pub struct LabData {
    pub record: LabRecord,
    /// `curve` first, then `curves`.
    pub curves: Vec<Vec<(f64, f64)>>,
    pub cracks: Option<Vec<MapCrack>>,
}

impl LabData {
    /// Reads the record and the files it names (relative to it).
    pub fn read(path: &Path) -> Result<LabData> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read lab record {}", path.display()))?;
        let record = LabRecord::from_ron_str(&text, &path.display().to_string())?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let read = |name: &str| -> Result<(String, String)> {
            let p = dir.join(name);
            let shown = p.display().to_string();
            let text = std::fs::read_to_string(&p).with_context(|| {
                format!(
                    "{}: cannot read the file named by the record: {shown}",
                    path.display()
                )
            })?;
            Ok((text, shown))
        };
        let mut curves = Vec::new();
        for name in record.curve.iter().chain(&record.curves) {
            let (text, shown) = read(name)?;
            curves.push(lab::parse_curve(&text, &shown)?);
        }
        let cracks = match &record.crack_map {
            Some(name) => {
                let (text, shown) = read(name)?;
                Some(lab::parse_crack_map(&text, &shown)?)
            }
            None => None,
        };
        Ok(LabData {
            record,
            curves,
            cracks,
        })
    }

    pub fn observables(&self) -> super::LabObservables {
        lab_observables(&self.record, &self.curves, self.cracks.as_deref())
    }

    pub fn programme(&self) -> Programme {
        Programme {
            brazilian: self.record.tensile_mpa.is_some(),
            confinement_ratio: super::confinement_ratio(&self.record),
        }
    }
}

/// The base calibrated on the record's UCS and E (mean over the seeds' UCS tests), with the
/// calibration log.
pub fn calibrated_base(
    scene: &Scene,
    lab: &LabRecord,
    seeds: usize,
    runner: &Runner,
) -> Result<(Scene, Vec<crate::studies::calibrate::Iteration>, bool)> {
    let (Some(u), Some(e)) = (lab.ucs_mpa, lab.young_gpa) else {
        return Ok((scene.clone(), Vec::new(), false));
    };
    let targets = Targets {
        ucs: u.value * MPA,
        young: e.value * 1e9,
    };
    let only_ucs = Programme {
        brazilian: false,
        confinement_ratio: None,
    };
    let mut iteration = 0;
    let mut measure = |s: &Scene| -> Result<(f64, f64)> {
        iteration += 1;
        let jobs: Vec<(String, Scene, Programme)> = (0..seeds)
            .map(|k| {
                let mut x = s.clone();
                x.seed = seed_of(scene, k);
                (format!("calibration_{iteration}_s{k}"), x, only_ucs)
            })
            .collect();
        let runs = runner.run_all(&jobs)?;
        let n = runs.len() as f64;
        let mean = |name: &str| runs.iter().map(|r| r.observables[name]).sum::<f64>() / n;
        Ok((mean("ucs_mpa") * MPA, mean("young_gpa") * 1e9))
    };
    let (calibrated, ok, log) = calibrate(scene, targets, 0.03, 5, &mut measure, &mut |_| {})?;
    Ok((calibrated, log, ok))
}

/// The winner re-run: the effect at its fitted strength, re-calibrated by one step of the
/// scaling law from its own UCS and E, over the seeds. Returns its sample.
pub fn verify(
    base: &Scene,
    effect: Effect,
    strength: f64,
    lab: &Observables,
    p: &Programme,
    seeds: usize,
    runner: &Runner,
) -> Result<Sample> {
    let with = effect.apply(base, strength);
    let jobs = |s: &Scene, tag: &str| -> Vec<(String, Scene, Programme)> {
        (0..seeds)
            .map(|k| {
                let mut x = s.clone();
                x.seed = seed_of(base, k);
                (
                    format!("verify_{}_{strength:.4}_{tag}_s{k}", effect.name()),
                    x,
                    *p,
                )
            })
            .collect()
    };
    let first = runner.run_all(&jobs(&with, "raw"))?;
    let first = sample_of(&first);
    let a = lab.get("young_gpa").zip(first.mean.get("young_gpa"));
    let b = lab.get("ucs_mpa").zip(first.mean.get("ucs_mpa"));
    let a = a.map(|(l, m)| l / m).unwrap_or(1.0);
    let b = b.map(|(l, m)| l / m).unwrap_or(1.0);
    let recal = scaled(&with, a, b);
    let runs = runner.run_all(&jobs(&recal, "recalibrated"))?;
    Ok(sample_of(&runs))
}

/// A class of self-test case: no effect, a library effect, or a change outside the library.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum CaseKind {
    None,
    Library(Effect),
    /// The contact stiffness ratio kn/ks × 2–3 (the base's is Table 1's 1.0; it sets Poisson's
    /// ratio): not a library effect. It replaced a lower grain friction (0.8 → 0.25–0.45),
    /// which left all nine records of the development seeds 3 and 4 within noise, so it could
    /// not test "unexplained".
    StiffnessRatio,
    /// Bond shear strengths × 0.45–0.65 (the shear/normal ratio changed): not a library effect.
    BondShearRatio,
}

impl CaseKind {
    /// Every class, in the order the self-test numbers its cases. Rolling resistance, the
    /// library's newest effect, comes last so that the cases of the others keep their numbers,
    /// and so their strength draws and seeds, from before it joined: a case k is the same case
    /// in every self-test of one seed.
    pub fn all() -> Vec<CaseKind> {
        let mut v = vec![CaseKind::None];
        v.extend(
            Effect::ALL
                .iter()
                .filter(|e| **e != Effect::RollingResistance)
                .map(|e| CaseKind::Library(*e)),
        );
        v.push(CaseKind::StiffnessRatio);
        v.push(CaseKind::BondShearRatio);
        v.push(CaseKind::Library(Effect::RollingResistance));
        v
    }

    pub fn label(self) -> String {
        match self {
            CaseKind::None => "none".into(),
            CaseKind::Library(e) => e.name().into(),
            CaseKind::StiffnessRatio => "foreign: kn/ks".into(),
            CaseKind::BondShearRatio => "foreign: bond shear/normal".into(),
        }
    }

    /// The verdict label a correct diagnosis gives.
    pub fn expected(self) -> String {
        match self {
            CaseKind::None => "no significant gap".into(),
            CaseKind::Library(e) => e.name().into(),
            _ => "unexplained".into(),
        }
    }

    /// The scene of a case of this kind at uniform draw `u` ∈ [0, 1) of its strength range
    /// (`case_axis` for a library effect), and the strength.
    pub fn apply(self, base: &Scene, u: f64) -> (Scene, f64) {
        match self {
            CaseKind::None => (base.clone(), 0.0),
            CaseKind::Library(e) => {
                let strength = e.strength_at(case_axis(e, u));
                (e.apply(base, strength), strength)
            }
            CaseKind::StiffnessRatio => {
                let f = 2.0 + u;
                let mut s = base.clone();
                s.material.kn_over_ks *= f;
                (s, f)
            }
            CaseKind::BondShearRatio => {
                let f = 0.45 + 0.2 * u;
                let mut s = base.clone();
                s.material.bond_shear_mean_mpa *= f;
                s.material.bond_shear_sd_mpa *= f;
                (s, f)
            }
        }
    }
}

/// How near the base a case's strength may lie, as a share of the way from the base to the end
/// of its range on that side. Only the ranges that run across the base need it (the Weibull
/// modulus, ~4.5 being the base's spread, and the resolution, 1 being the base itself): a draw
/// there is a record without an effect labelled as one. Every other range starts at least 17 %
/// of the way from the base (platen friction and rolling resistance 0.1 of 0.6).
pub const CASE_NEAR_BASE: f64 = 0.25;

/// The axis coordinate of effect `e` at uniform draw `u` ∈ [0, 1): uniform over the library's
/// range (its lowest to its highest grid strength), less the band of `CASE_NEAR_BASE` on each
/// side of the base where the range runs across it.
pub fn case_axis(e: Effect, u: f64) -> f64 {
    let g = e.grid();
    let (a, b) = (e.axis(g[0]), e.axis(g[2]));
    let (lo, hi) = (a.min(b), a.max(b));
    let off = e.off();
    if off <= lo || off >= hi {
        return lo + u * (hi - lo);
    }
    let keep = 1.0 - CASE_NEAR_BASE;
    let below = keep * (off - lo);
    let t = u * keep * (hi - lo);
    if t < below {
        lo + t
    } else {
        off + CASE_NEAR_BASE * (hi - off) + (t - below)
    }
}

/// A synthetic lab record from the runs of `runs.len()` specimens: each scalar the mean over the
/// specimens of the value with the measurement noise of its default uncertainty; every
/// specimen's curve (with 0.3 % of the UCS of noise on each point), named `curve_J.csv`. The
/// crack map (written by the caller) holds every specimen's cracks.
pub fn synthetic_record(
    runs: &[ProgrammeRun],
    confinement_ratio: f64,
    rng: &mut impl Rng,
) -> (LabRecord, Vec<Vec<(f64, f64)>>) {
    let m = runs.len().max(1);
    let mut noisy = |name: &str, key: &str, scale_by_ucs: bool| -> Option<f64> {
        let mut sum = 0.0;
        for r in runs {
            let o = &r.observables;
            let v = o.get(key)? * if scale_by_ucs { o["ucs_mpa"] } else { 1.0 };
            let (sd, relative) = lab::default_sd(name);
            let sd = if relative { sd * v.abs() } else { sd };
            sum += v + Normal::new(0.0, sd).unwrap().sample(rng);
        }
        Some(sum / m as f64)
    };
    let measured = |v: Option<f64>| v.map(|value| Measured { value, sd: None });
    let ucs = noisy("ucs_mpa", "ucs_mpa", false);
    let young = noisy("young_gpa", "young_gpa", false);
    let poisson = noisy("poisson", "poisson", false).map(|v| v.clamp(-0.99, 0.99));
    let tensile = noisy("tensile_mpa", "tensile_ratio", true);
    let ci = noisy("ci_mpa", "ci_ratio", true);
    let cd = noisy("cd_mpa", "cd_ratio", true);
    let ae = noisy("ae_peak_stress_mpa", "ae_peak_ratio", true);
    let confined_poisson =
        noisy("confined_poisson", "confined_poisson", false).map(|v| v.clamp(-0.99, 0.99));
    let mut record = LabRecord {
        version: lab::LAB_VERSION,
        name: "synthetic".into(),
        source: "rockdem gap selftest".into(),
        specimens: m,
        ucs_mpa: measured(ucs),
        young_gpa: measured(young),
        poisson: measured(poisson),
        tensile_mpa: measured(tensile),
        ci_mpa: measured(ci),
        cd_mpa: measured(cd),
        ae_peak_stress_mpa: measured(ae),
        confined: Vec::new(),
        curve: None,
        curves: (0..m).map(|j| format!("curve_{j}.csv")).collect(),
        crack_map: Some("cracks.csv".into()),
        calibrate_on: vec!["ucs_mpa".into(), "young_gpa".into()],
    };
    // The confined tests at one σ3 (the ratio × the mean true UCS), their peaks averaged.
    let ucs_true = runs.iter().map(|r| r.observables["ucs_mpa"]).sum::<f64>() / m as f64;
    let s3 = confinement_ratio * ucs_true;
    let mut peaks = Vec::new();
    for r in runs {
        if let Some(gain) = r.observables.get("confinement_gain") {
            let u = r.observables["ucs_mpa"];
            // The run's confined test was at ratio × its own UCS: its peak, rescaled to σ3.
            let peak = u + gain * s3;
            let (sd, _) = lab::default_sd("confined_peak_mpa");
            peaks.push(peak + Normal::new(0.0, sd * peak).unwrap().sample(rng));
        }
    }
    if !peaks.is_empty() {
        record.confined.push(lab::Confined {
            sigma3_mpa: s3,
            peak_mpa: Measured {
                value: peaks.iter().sum::<f64>() / peaks.len() as f64,
                sd: None,
            },
            poisson: measured(confined_poisson),
        });
    }
    let point_noise = Normal::new(0.0, 0.003 * ucs_true * MPA).unwrap();
    let curves = runs
        .iter()
        .map(|r| {
            r.curve
                .iter()
                .map(|&(e, s)| (e, s + point_noise.sample(rng)))
                .collect()
        })
        .collect();
    (record, curves)
}

/// One scored self-test case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    pub case: usize,
    pub kind: CaseKind,
    pub strength: f64,
    pub seed: u64,
    /// Tuning (thresholds chosen on it) or scoring.
    pub tuning: bool,
    pub verdict: String,
    pub expected: String,
    pub correct: bool,
    /// χ² over the held-out observables before and after (the winner's, at its fitted strength).
    pub chi2_before: f64,
    pub chi2_after: f64,
    pub held_out: usize,
    /// `Diagnosis::improvement_limit` of its record.
    pub improvement_limit: f64,
    /// For a library effect: the shift its true strength must show to be named without noise,
    /// `improvement_limit` + the effect's penalty.
    pub naming_margin: Option<f64>,
    /// The three largest residuals before, (observable, z).
    pub largest: Vec<(String, f64)>,
    /// For a library effect: the held-out χ² its true strength would show against the base
    /// without noise (`Library::expected_shift`).
    pub expected_shift: Option<f64>,
}

/// The case's diagnosis label and χ² before/after.
pub fn judge(d: &Diagnosis) -> (String, f64, f64) {
    let before = d
        .ranking
        .iter()
        .find(|c| c.effect.is_none())
        .map(|c| c.chi2)
        .unwrap_or(f64::NAN);
    let after = match d.verdict {
        Verdict::Effect { effect, .. } => d
            .ranking
            .iter()
            .find(|c| c.effect == Some(effect))
            .map(|c| c.chi2)
            .unwrap_or(before),
        _ => before,
    };
    (d.verdict.label(), before, after)
}

/// Diagnoses the case records in `cases` (the LabData read back from disk) with thresholds `t`:
/// each case's scored result and its whole diagnosis.
pub fn diagnose_cases(
    cases: &[(usize, CaseKind, f64, u64, bool, LabData)],
    library: &Library,
    t: &Thresholds,
) -> Vec<(CaseResult, Diagnosis)> {
    cases
        .iter()
        .map(|(case, kind, strength, seed, tuning, data)| {
            let lab = data.observables();
            let d = diagnose(&lab, &data.record.calibrate_on, library, t);
            let (verdict, before, after) = judge(&d);
            let expected = kind.expected();
            let mut largest: Vec<(String, f64)> = d
                .before
                .iter()
                .filter(|r| !r.calibration)
                .map(|r| (r.observable.clone(), r.z))
                .collect();
            largest.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            largest.truncate(3);
            let result = CaseResult {
                case: *case,
                kind: *kind,
                strength: *strength,
                seed: *seed,
                tuning: *tuning,
                correct: verdict == expected,
                verdict,
                expected,
                chi2_before: before,
                chi2_after: after,
                held_out: d.held_out,
                improvement_limit: d.improvement_limit,
                naming_margin: match kind {
                    CaseKind::Library(e) => d
                        .ranking
                        .iter()
                        .find(|c| c.effect == Some(*e))
                        .map(|c| d.improvement_limit + c.penalty),
                    _ => None,
                },
                largest,
                expected_shift: match kind {
                    CaseKind::Library(e) => {
                        Some(library.expected_shift(&lab, &data.record.calibrate_on, *e, *strength))
                    }
                    _ => None,
                },
            };
            (result, d)
        })
        .collect()
}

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

/// The random draws of case `k`: its strength draw and its noise stream, from the self-test
/// seed, apart from the library's seeds.
pub fn case_rng(seed: u64, k: usize) -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ (0x5E1F_7E57 + k as u64 * 7919))
}

/// The most specimens a synthetic record may hold: `case_seed` spaces the cases' seeds by one
/// more than this.
pub const MAX_SPECIMENS: usize = 16;

/// The seed of case `k`'s first specimen (specimen j has this + j): far from the library's,
/// and `MAX_SPECIMENS` + 1 apart, so a record's specimens never share a packing with the next
/// case's.
pub fn case_seed(base: &Scene, k: usize) -> u64 {
    base.seed
        .wrapping_add(100_000 + (MAX_SPECIMENS as u64 + 1) * k as u64)
}

/// How many blind cases the self-test makes and how big each record is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SelftestPlan {
    /// Cases per class the thresholds are tuned on.
    pub tuning: usize,
    /// Cases per class that are scored.
    pub scoring: usize,
    /// Specimens per synthetic record (of each test), at most `MAX_SPECIMENS`.
    pub specimens: usize,
}

impl SelftestPlan {
    /// The full self-test: 2 tuning and 3 scoring cases per class (30 scored over 10 classes),
    /// five specimens of each test per record, as the ISRM suggested methods ask for.
    pub fn full() -> Self {
        Self {
            tuning: 2,
            scoring: 3,
            specimens: 5,
        }
    }

    /// The reduced one (CI): 1 tuning and 2 scoring cases per class, three specimens each.
    pub fn quick() -> Self {
        Self {
            tuning: 1,
            scoring: 2,
            specimens: 3,
        }
    }

    /// Programmes the cases run.
    pub fn case_runs(&self) -> usize {
        CaseKind::all().len() * (self.tuning + self.scoring) * self.specimens
    }
}

/// The whole diagnosis of a lab record against a scene, with its report.
pub fn run_gap(
    data: &LabData,
    lab_path: &Path,
    scene: &Scene,
    dir: &Path,
    options: &GapOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<super::report::GapReport> {
    let t0 = std::time::Instant::now();
    let lab = data.observables();
    let programme = data.programme();
    let runner = Runner {
        dir: dir.to_path_buf(),
        parallel: options.parallel,
        progress,
    };
    let scene = match options.particles {
        Some(n) => with_particles(scene, n),
        None => scene.clone(),
    };
    let (base, calibration, converged) =
        calibrated_base(&scene, &data.record, options.seeds, &runner)?;
    let jobs = library_jobs(&base, &programme, options.library_seeds());
    let runs = runner.run_all(&jobs)?;
    let library = library_from(&runs, options.library_seeds());
    let d = diagnose(
        &lab,
        &data.record.calibrate_on,
        &library,
        &options.thresholds,
    );
    let chi2_before = d
        .ranking
        .iter()
        .find(|c| c.effect.is_none())
        .map(|c| c.chi2)
        .unwrap_or(f64::NAN);
    let mut curves = Vec::new();
    if let Some(c) = data.curves.first() {
        curves.push(("lab".to_string(), super::report::normalised(c)));
    }
    curves.push((
        "calibrated base (seed 1)".to_string(),
        super::report::normalised(&runs[0].curve),
    ));
    let (mut after, mut chi2_after_fit, mut chi2_after_rerun) = (None, None, None);
    let mut verify_runs = 0;
    if let Verdict::Effect { effect, strength } = d.verdict {
        let sample = verify(
            &base,
            effect,
            strength,
            &lab.value,
            &programme,
            options.seeds,
            &runner,
        )?;
        verify_runs = 2 * options.seeds;
        let r = super::residuals(
            &lab,
            &sample.mean,
            &library.base.sd,
            sample.n,
            &data.record.calibrate_on,
            d.z_limit,
        );
        chi2_after_rerun = Some(super::chi2(&r));
        chi2_after_fit = d
            .ranking
            .iter()
            .find(|c| c.effect == Some(effect))
            .map(|c| c.chi2);
        after = Some(r);
        let first = format!(
            "verify_{}_{strength:.4}_recalibrated_s0.json",
            effect.name()
        );
        if let Ok(text) = std::fs::read_to_string(dir.join("runs").join(first)) {
            if let Ok(run) = serde_json::from_str::<ProgrammeRun>(&text) {
                curves.push((
                    format!("with {} (re-calibrated, seed 1)", effect.name()),
                    super::report::normalised(&run.curve),
                ));
            }
        }
    }
    Ok(super::report::GapReport {
        lab: if data.record.name.is_empty() {
            lab_path.display().to_string()
        } else {
            data.record.name.clone()
        },
        lab_file: lab_path.display().to_string(),
        scene: scene.name.clone(),
        seeds: options.seeds,
        base_seeds: options.library_seeds().base(),
        particles: runs[0].particles,
        calibration_converged: converged,
        calibration: calibration.clone(),
        diagnosis: d,
        after,
        chi2_before,
        chi2_after_fit,
        chi2_after_rerun,
        runs: calibration.len() * options.seeds + jobs.len() + verify_runs,
        wall_s: t0.elapsed().as_secs_f64(),
        curves,
    })
}

/// The self-test: the library of `base` (uncalibrated: each synthetic record is matched on UCS
/// and E by the scaling law, as every candidate is), then `tune + score` cases per class —
/// records written to DIR/cases/NNN/ and read back blind — the thresholds chosen on the tuning
/// cases, the scoring cases judged with them.
pub fn run_selftest(
    base: &Scene,
    dir: &Path,
    options: &GapOptions,
    plan: SelftestPlan,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<super::report::SelftestReport> {
    anyhow::ensure!(
        (2..=MAX_SPECIMENS).contains(&plan.specimens),
        "a synthetic record of {} specimens: the self-test takes 2 to {MAX_SPECIMENS} (a record's \
         seed-to-seed spread needs two; more would reach the next case's packings)",
        plan.specimens
    );
    let t0 = std::time::Instant::now();
    let base = match options.particles {
        Some(n) => with_particles(base, n),
        None => base.clone(),
    };
    const CONFINEMENT: f64 = 0.1;
    let programme = Programme {
        brazilian: true,
        confinement_ratio: Some(CONFINEMENT),
    };
    let runner = Runner {
        dir: dir.to_path_buf(),
        parallel: options.parallel,
        progress,
    };
    let jobs = library_jobs(&base, &programme, options.library_seeds());
    // Cases: per class, `tune` tuning cases then `score` scoring ones.
    let mut specs = Vec::new();
    let mut k = 0;
    for kind in CaseKind::all() {
        for j in 0..plan.tuning + plan.scoring {
            let mut rng = case_rng(base.seed, k);
            let (mut scene, strength) = kind.apply(&base, rng.random::<f64>());
            scene.seed = case_seed(&base, k);
            specs.push((k, kind, strength, scene.seed, j < plan.tuning, scene));
            k += 1;
        }
    }
    let mut all_jobs = jobs.clone();
    for s in &specs {
        for j in 0..plan.specimens {
            let mut scene = s.5.clone();
            scene.seed = s.3.wrapping_add(j as u64);
            all_jobs.push((format!("case_{:03}_{j}", s.0), scene, programme));
        }
    }
    let runs = runner.run_all(&all_jobs)?;
    let library = library_from(&runs[..jobs.len()], options.library_seeds());
    let mut cases = Vec::new();
    for (spec, run) in specs.iter().zip(runs[jobs.len()..].chunks(plan.specimens)) {
        let case_dir = dir.join("cases").join(format!("{:03}", spec.0));
        std::fs::create_dir_all(&case_dir)?;
        let mut rng = case_rng(base.seed ^ 0xA5A5, spec.0);
        let (record, curves) = synthetic_record(run, CONFINEMENT, &mut rng);
        for (name, curve) in record.curves.iter().zip(&curves) {
            std::fs::write(case_dir.join(name), lab::curve_csv(curve))?;
        }
        let cracks: Vec<MapCrack> = run
            .iter()
            .zip(0..)
            .flat_map(|(r, j)| r.cracks.iter().map(move |&c| MapCrack { specimen: j, ..c }))
            .collect();
        std::fs::write(case_dir.join("cracks.csv"), lab::crack_map_csv(&cracks))?;
        std::fs::write(case_dir.join("lab.ron"), record.to_ron_string())?;
        // The truth, kept apart from the record the diagnosis reads.
        crate::io::output::write_json(
            &case_dir.join("truth.json"),
            &serde_json::json!({"kind": spec.1.label(), "strength": spec.2, "seed": spec.3}),
        )?;
        let data = LabData::read(&case_dir.join("lab.ron"))?;
        cases.push((spec.0, spec.1, spec.2, spec.3, spec.4, data));
    }
    let (thresholds, tuning_accuracy, tuning_grid) = tune(&cases, &library);
    let mut results = Vec::new();
    for (result, d) in diagnose_cases(&cases, &library, &thresholds) {
        // Each case's evidence beside its record: the residuals before, every candidate's after.
        let path = dir
            .join("cases")
            .join(format!("{:03}", result.case))
            .join("diagnosis.json");
        crate::io::output::write_json(&path, &d)?;
        results.push(result);
    }
    // How visible each library strength is to a record like the cases' (the first one's
    // uncertainties: every case record has the same observables and default sds).
    let detectability = cases.first().map_or_else(Vec::new, |first| {
        let lab = first.5.observables();
        Effect::ALL
            .iter()
            .flat_map(|e| e.grid().map(|g| (*e, g)))
            .map(|(e, g)| {
                let shift = library.expected_shift(&lab, &first.5.record.calibrate_on, e, g);
                (e.name().to_string(), g, shift)
            })
            .collect()
    });
    let setup = super::report::SelftestSetup {
        particles: runs[0].particles,
        seeds: options.library_seeds(),
        specimens: plan.specimens,
        library_packings: (
            seed_of(&base, 0),
            seed_of(&base, options.library_seeds().base() - 1),
        ),
        case_packings: (
            case_seed(&base, 0),
            case_seed(&base, specs.len() - 1).wrapping_add(plan.specimens as u64 - 1),
        ),
        library_runs: jobs.len(),
        wall_s: t0.elapsed().as_secs_f64(),
        thresholds,
        tuning_accuracy,
        tuning_grid,
        detectability,
    };
    Ok(super::report::SelftestReport::new(results, setup))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(v: f64) -> ProgrammeRun {
        ProgrammeRun {
            observables: [("ucs_mpa".to_string(), v)].into_iter().collect(),
            curve: Vec::new(),
            cracks: Vec::new(),
            particles: 0,
            wall_s: 0.0,
            key: 0,
        }
    }

    /// A library caller gets the CLI's bound too: a record of 1 or of `MAX_SPECIMENS` + 1
    /// specimens is refused before anything runs or is written.
    #[test]
    fn selftest_refuses_records_it_cannot_honour() {
        let base = Scene::from_ron_str(
            include_str!("../../../scenes/heishan_ucs.ron"),
            "scenes/heishan_ucs.ron",
        )
        .unwrap();
        let dir = std::env::temp_dir().join(format!("rockdem_refuse_{}", std::process::id()));
        for specimens in [0, 1, MAX_SPECIMENS + 1] {
            let plan = SelftestPlan {
                specimens,
                ..SelftestPlan::quick()
            };
            let err = run_selftest(&base, &dir, &GapOptions::default(), plan, &|_| {})
                .expect_err("refused");
            assert!(
                err.to_string().contains(&format!("{specimens} specimens")),
                "{err}"
            );
            assert!(!dir.exists(), "nothing written for {specimens}");
        }
    }

    /// Cases are drawn over the whole range, less a quarter of the way to the base on each side
    /// where the range crosses it: the resolution's ends are reached, 1.0 (the base) is not.
    #[test]
    fn case_strengths_keep_off_the_base() {
        let at = |u: f64| Effect::Resolution.strength_at(case_axis(Effect::Resolution, u));
        assert!((at(0.0) - 0.75).abs() < 1e-12);
        assert!((at(1.0) - 2.0).abs() < 1e-12);
        let (near_below, near_above) = (0.75f64.ln() * 0.25, 2f64.ln() * 0.25);
        let mut sides = [0usize; 2];
        for k in 0..1000 {
            let a = case_axis(Effect::Resolution, (k as f64 + 0.5) / 1000.0);
            assert!(a <= near_below + 1e-12 || a >= near_above - 1e-12, "{a}");
            sides[usize::from(a > 0.0)] += 1;
        }
        // Uniform over what is kept: the shares are the kept lengths' (0.216 and 0.520 of ln).
        let share = sides[0] as f64 / 1000.0;
        let expected = -0.75f64.ln() / (2f64.ln() - 0.75f64.ln());
        assert!((share - expected).abs() < 2e-3, "{share} {expected}");
        // A range that does not cross the base is drawn whole.
        let g = Effect::Microcracks.grid();
        assert_eq!(case_axis(Effect::Microcracks, 0.0), g[0]);
        assert!((case_axis(Effect::Microcracks, 0.5) - 0.5 * (g[0] + g[2])).abs() < 1e-12);
    }

    /// Packings that shift every configuration alike (common random numbers): an entry that
    /// adds exactly 2 to the base on the same packings sits exactly 2 above the base's mean
    /// over all its seeds, though its own seeds' mean is not (β = 1); a resolution entry (new
    /// packings) keeps its own mean.
    #[test]
    fn paired_entries_carry_their_change_onto_the_base_mean() {
        let seeds = LibrarySeeds::new(3, 8);
        let packing = |k: usize| [0.9, -0.4, 1.3, -2.0, 0.1, 0.5, -0.7, 0.3][k];
        let layout = seeds.layout();
        assert_eq!(layout.len(), 1 + 3 * Effect::ALL.len());
        assert_eq!(seeds.runs(), 8 + 3 * 8 + 6 * 3 * 3 + 2);
        let mut runs = Vec::new();
        for (effect, _, range) in &layout {
            for k in 0..range.len() {
                let shift = match effect {
                    None => 0.0,
                    Some(Effect::Resolution) => 5.0 + 0.5 * packing(7 - k),
                    Some(_) => 2.0,
                };
                runs.push(run(100.0 + packing(k) + shift));
            }
        }
        runs.extend([run(0.0), run(0.0)]);
        let library = library_from(&runs, seeds);
        let base = library.base.mean["ucs_mpa"];
        let all: f64 = (0..8).map(packing).sum::<f64>() / 8.0;
        assert!((base - (100.0 + all)).abs() < 1e-12);
        assert_eq!(library.base.n, 8);
        for (effect, _, sample) in &library.entries {
            let m = sample.mean["ucs_mpa"];
            if *effect == Effect::Resolution {
                let own: f64 = (0..8)
                    .map(|k| 100.0 + packing(k) + 5.0 + 0.5 * packing(7 - k))
                    .sum::<f64>()
                    / 8.0;
                assert!((m - own).abs() < 1e-12, "{m} {own}");
            } else {
                assert!((m - base - 2.0).abs() < 1e-12, "{effect:?}: {m} vs {base}");
            }
        }
        // Deviations: the base's 8 runs and the 18 paired configurations' 3 each.
        assert_eq!(library.deviations.len(), 8 + 6 * 3 * 3);
    }

    /// Entries whose runs do not follow the base's packings (β = 0) keep their own means.
    #[test]
    fn entries_that_do_not_follow_the_packing_keep_their_means() {
        let seeds = LibrarySeeds::new(3, 8);
        let packing = |k: usize| [0.9, -0.4, 1.3, -2.0, 0.1, 0.5, -0.7, 0.3][k];
        // Departures (1.7, −0.4, −1.3)/2: orthogonal to the base's first three (0.9, −0.4, 1.3)
        // about their mean, so the covariance and β are 0.
        let own = |k: usize| [1.85, 0.8, 0.35][k];
        let mut runs = Vec::new();
        for (effect, _, range) in seeds.layout() {
            for k in 0..range.len() {
                runs.push(run(match effect {
                    None | Some(Effect::Resolution) => 100.0 + packing(k),
                    Some(_) => 102.0 + own(k),
                }));
            }
        }
        runs.extend([run(0.0), run(0.0)]);
        let b: Vec<f64> = (0..3).map(packing).collect();
        let bm = b.iter().sum::<f64>() / 3.0;
        let em = (0..3).map(own).sum::<f64>() / 3.0;
        let cov: f64 = (0..3).map(|k| (own(k) - em) * (b[k] - bm)).sum();
        assert!(cov.abs() < 1e-12, "the draws are not orthogonal: {cov}");
        let library = library_from(&runs, seeds);
        for (effect, _, sample) in &library.entries {
            if *effect != Effect::Resolution {
                assert!((sample.mean["ucs_mpa"] - (102.0 + em)).abs() < 1e-12);
            }
        }
    }
}
