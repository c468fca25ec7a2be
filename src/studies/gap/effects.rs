//! The effect library's entries: each effect the base model leaves out, as a switch on the
//! scene with a strength axis.

use crate::scene::Scene;
use serde::{Deserialize, Serialize};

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
