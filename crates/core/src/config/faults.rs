//! The faults beside the crack as parameters (`spall.*`, `pitting.*`, `chip.*`,
//! `missing_tooth.*`): one of each kind, each on its own tooth of either gear; and the run-out
//! of each gear (`eccentricity.*`, not a tooth fault); all of zero severity by default
//! (docs/design/faults.md).

use crate::physics::{
    Chip, Eccentricity, FaultKind, GearSide, PairGeometry, PhysicsError, Pitting, Spall,
    ToothFault, tooth_fault::check_fault,
};

/// A rectangular spall on the loaded flank.
#[derive(Debug, Clone, PartialEq)]
pub struct SpallConfig {
    /// Gear carrying the spall (default: driven).
    pub gear: GearSide,
    /// Spalled tooth (default: 0).
    pub tooth: u32,
    /// Depth below the flank, m; 0 is healthy (default: 0).
    pub depth_m: f64,
    /// Extent along the profile (involute arc length), m (default: 0.001).
    pub length_m: f64,
    /// Extent across the face width, m (default: 0.005).
    pub width_m: f64,
    /// Radial offset of its centre from the pitch circle, m, + toward the tip (default: 0).
    pub center_offset_m: f64,
    /// Offset of its centre from mid-face across the face, m (default: 0).
    pub face_offset_m: f64,
}

impl Default for SpallConfig {
    fn default() -> Self {
        Self {
            gear: GearSide::Driven,
            tooth: 0,
            depth_m: 0.0,
            length_m: 1.0e-3,
            width_m: 5.0e-3,
            center_offset_m: 0.0,
            face_offset_m: 0.0,
        }
    }
}

/// A seeded field of pits on the loaded flank.
#[derive(Debug, Clone, PartialEq)]
pub struct PittingConfig {
    /// Gear carrying the pits (default: driven).
    pub gear: GearSide,
    /// Pitted tooth (default: 0).
    pub tooth: u32,
    /// Number of pits; 0 is healthy (default: 0).
    pub count: u32,
    /// Smallest pit radius, m (default: 0.0002).
    pub min_radius_m: f64,
    /// Largest pit radius, m (default: 0.0005).
    pub max_radius_m: f64,
    /// Pit depth, m (default: 0.0001).
    pub depth_m: f64,
    /// Lower edge of the band of pit centres, radial offset from the pitch circle, m
    /// (default: -0.001).
    pub region_from_offset_m: f64,
    /// Upper edge of that band, m (default: 0.001).
    pub region_to_offset_m: f64,
    /// Seed of the pit field (default: 1).
    pub seed: u32,
}

impl Default for PittingConfig {
    fn default() -> Self {
        Self {
            gear: GearSide::Driven,
            tooth: 0,
            count: 0,
            min_radius_m: 0.2e-3,
            max_radius_m: 0.5e-3,
            depth_m: 0.1e-3,
            region_from_offset_m: -1.0e-3,
            region_to_offset_m: 1.0e-3,
            seed: 1,
        }
    }
}

/// A chip at the tip corner (tooth breakage).
#[derive(Debug, Clone, PartialEq)]
pub struct ChipConfig {
    /// Gear carrying the chip (default: driven).
    pub gear: GearSide,
    /// Chipped tooth (default: 0).
    pub tooth: u32,
    /// Radial extent from the tip circle, m; 0 is healthy (default: 0).
    pub length_m: f64,
    /// Face width removed at the tip, m; the face width breaks the tip off (default: 0.01).
    pub width_m: f64,
}

impl Default for ChipConfig {
    fn default() -> Self {
        Self {
            gear: GearSide::Driven,
            tooth: 0,
            length_m: 0.0,
            width_m: 10.0e-3,
        }
    }
}

/// A missing tooth.
#[derive(Debug, Clone, PartialEq)]
pub struct MissingToothConfig {
    /// Gear missing the tooth (default: driven).
    pub gear: GearSide,
    /// The missing tooth, -1 for none (default: -1).
    pub tooth: i64,
}

impl Default for MissingToothConfig {
    fn default() -> Self {
        Self {
            gear: GearSide::Driven,
            tooth: -1,
        }
    }
}

/// All faults beside the crack.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FaultsConfig {
    /// `spall.*`.
    pub spall: SpallConfig,
    /// `pitting.*`.
    pub pitting: PittingConfig,
    /// `chip.*`.
    pub chip: ChipConfig,
    /// `missing_tooth.*`.
    pub missing_tooth: MissingToothConfig,
    /// `eccentricity.*`: the run-out of each gear (amplitude m, phase rad); zero is healthy.
    pub eccentricity: Eccentricity,
}

impl FaultsConfig {
    /// The faults as the physics sees them, with the parameter prefix of each; zero-severity
    /// ones included (the engine drops them).
    pub fn to_named_faults(&self) -> Vec<(&'static str, ToothFault)> {
        let s = &self.spall;
        let p = &self.pitting;
        let c = &self.chip;
        let mut faults = vec![
            (
                "spall",
                ToothFault {
                    gear: s.gear,
                    tooth: s.tooth,
                    kind: FaultKind::Spall(Spall {
                        center_offset_m: s.center_offset_m,
                        length_m: s.length_m,
                        width_m: s.width_m,
                        face_offset_m: s.face_offset_m,
                        depth_m: s.depth_m,
                    }),
                },
            ),
            (
                "pitting",
                ToothFault {
                    gear: p.gear,
                    tooth: p.tooth,
                    kind: FaultKind::Pitting(Pitting {
                        count: p.count,
                        min_radius_m: p.min_radius_m,
                        max_radius_m: p.max_radius_m,
                        depth_m: p.depth_m,
                        region_offset_m: (p.region_from_offset_m, p.region_to_offset_m),
                        seed: u64::from(p.seed),
                    }),
                },
            ),
            (
                "chip",
                ToothFault {
                    gear: c.gear,
                    tooth: c.tooth,
                    kind: FaultKind::Chip(Chip {
                        length_m: c.length_m,
                        width_m: c.width_m,
                    }),
                },
            ),
        ];
        if let Ok(tooth) = u32::try_from(self.missing_tooth.tooth) {
            faults.push((
                "missing_tooth",
                ToothFault {
                    gear: self.missing_tooth.gear,
                    tooth,
                    kind: FaultKind::Missing,
                },
            ));
        }
        faults
    }

    /// The faults as the physics sees them.
    pub fn to_faults(&self) -> Vec<ToothFault> {
        self.to_named_faults().into_iter().map(|(_, f)| f).collect()
    }

    /// Checks every fault on `geometry` and that no tooth carries two faults, counting the
    /// cracked teeth `cracked` (those of depth > 0). Errors name the parameter.
    pub fn validate(
        &self,
        geometry: &PairGeometry,
        cracked: &[(GearSide, u32)],
    ) -> Result<(), (String, String)> {
        let module_m = 2.0 * geometry.driver.pitch_radius_m / f64::from(geometry.driver.teeth);
        self.eccentricity.validate(module_m).map_err(|e| match e {
            PhysicsError::OutOfRange { field, .. } => (field.to_owned(), e.to_string()),
            other => ("eccentricity".to_owned(), other.to_string()),
        })?;
        if self.missing_tooth.tooth < -1 {
            return Err((
                "missing_tooth.tooth".into(),
                format!("{}: use -1 for none", self.missing_tooth.tooth),
            ));
        }
        let mut taken: Vec<(GearSide, u32, &str)> =
            cracked.iter().map(|&(g, t)| (g, t, "crack")).collect();
        for (prefix, fault) in self.to_named_faults() {
            let teeth = geometry.gear(fault.gear).teeth;
            if fault.tooth >= teeth {
                return Err((
                    format!("{prefix}.tooth"),
                    format!(
                        "tooth {} does not exist on the {} gear (0..{})",
                        fault.tooth,
                        fault.gear.as_str(),
                        teeth - 1
                    ),
                ));
            }
            check_fault(&fault, geometry).map_err(|e| {
                let text = match e {
                    PhysicsError::InvalidFault(m) => m,
                    other => other.to_string(),
                };
                (prefix.to_owned(), text)
            })?;
            if fault.is_healthy() {
                continue;
            }
            if let Some((_, _, other)) = taken
                .iter()
                .find(|(g, t, _)| *g == fault.gear && *t == fault.tooth)
            {
                return Err((
                    format!("{prefix}.tooth"),
                    format!(
                        "tooth {} of the {} gear already has a {other}; give each fault its own tooth",
                        fault.tooth,
                        fault.gear.as_str()
                    ),
                ));
            }
            taken.push((fault.gear, fault.tooth, prefix));
        }
        Ok(())
    }

    /// The faults of non-zero severity, for labels: (kind, gear, tooth, severity in m or count).
    pub fn active(&self) -> Vec<(&'static str, GearSide, u32, f64)> {
        self.to_named_faults()
            .into_iter()
            .filter(|(_, f)| !f.is_healthy())
            .map(|(name, f)| {
                let severity = match &f.kind {
                    FaultKind::Spall(s) => s.depth_m,
                    FaultKind::Pitting(p) => f64::from(p.count),
                    FaultKind::Chip(c) => c.length_m,
                    FaultKind::Missing => 1.0,
                };
                (name, f.gear, f.tooth, severity)
            })
            .collect()
    }
}
