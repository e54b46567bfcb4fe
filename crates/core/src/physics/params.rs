//! Parameters of the physical gear pair: geometry, material, cracks.
//!
//! Plain data with documented defaults (the seed's gear pair, Nguyen et al. 2025 Table 2, with
//! the corrections of `docs/design/physics.md` section 6) and one validation step each. Angles are stored in
//! degrees where a person types them (`_deg`), everything else in SI units.

use super::PhysicsError;

/// Which gear of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GearSide {
    /// Gear 1, the driver (the seed's "pinion", 30 teeth).
    Driver,
    /// Gear 2, the driven gear (25 teeth; carries the crack by default).
    Driven,
}

impl GearSide {
    /// The name used in parameters, CSV columns and messages.
    pub fn as_str(self) -> &'static str {
        match self {
            GearSide::Driver => "driver",
            GearSide::Driven => "driven",
        }
    }

    /// Index of the side in `[driver, driven]` arrays (the engine's blocks, the topics, the
    /// stiffness tables all order the two gears so).
    pub fn index(self) -> usize {
        match self {
            GearSide::Driver => 0,
            GearSide::Driven => 1,
        }
    }

    /// The other gear of the pair.
    pub fn other(self) -> Self {
        match self {
            GearSide::Driver => GearSide::Driven,
            GearSide::Driven => GearSide::Driver,
        }
    }

    /// Parses `driver` or `driven`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "driver" => Some(GearSide::Driver),
            "driven" => Some(GearSide::Driven),
            _ => None,
        }
    }
}

/// How the tooth is held at its root.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RootModel {
    /// The tooth is a cantilever down to the root circle (a straight extension of constant
    /// thickness between root and base circle) on an elastic fillet foundation (Sainsot et al.
    /// 2004). The project default (docs/design/physics.md section 2).
    FilletFoundation,
    /// Tian 2004 / Wu et al. 2008: the involute cantilever clamped rigidly at the base circle,
    /// no foundation. About 2-3 times stiffer; offered because many papers use it.
    ClampedAtBase,
}

impl RootModel {
    /// The name used in parameters.
    pub fn as_str(self) -> &'static str {
        match self {
            RootModel::FilletFoundation => "fillet_foundation",
            RootModel::ClampedAtBase => "clamped_at_base",
        }
    }

    /// Parses `fillet_foundation` or `clamped_at_base`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "fillet_foundation" => Some(RootModel::FilletFoundation),
            "clamped_at_base" => Some(RootModel::ClampedAtBase),
            _ => None,
        }
    }
}

/// Geometry of the spur gear pair (standard teeth, no profile shift).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GearPairParams {
    /// Teeth of the driver, gear 1 (default: 30).
    pub driver_teeth: u32,
    /// Teeth of the driven gear, gear 2 (default: 25).
    pub driven_teeth: u32,
    /// Module in metres (default: 0.002).
    pub module_m: f64,
    /// Face width in metres, both gears (default: 0.020).
    pub face_width_m: f64,
    /// Pressure angle in degrees (default: 20).
    pub pressure_angle_deg: f64,
    /// Addendum coefficient h_a (default: 1.0).
    pub addendum_coefficient: f64,
    /// Tip clearance coefficient c; the dedendum is (h_a + c) m (default: 0.25).
    pub clearance_coefficient: f64,
    /// Rack tip (fillet) radius coefficient rho_f, ISO 53 profile A (default: 0.38).
    pub fillet_radius_coefficient: f64,
    /// Bore radius of the driver in metres, used by the fillet foundation (default: 0.010).
    /// The seed does not give it; the foundation is ~55 % of the pair compliance, so it matters
    /// (7.6 mm gives about -15 % mean stiffness, 12.5 mm about +7 %).
    pub driver_bore_radius_m: f64,
    /// Bore radius of the driven gear in metres (default: 0.010).
    pub driven_bore_radius_m: f64,
    /// How the tooth root is modelled (default: fillet_foundation).
    pub root_model: RootModel,
}

impl Default for GearPairParams {
    fn default() -> Self {
        Self {
            driver_teeth: 30,
            driven_teeth: 25,
            module_m: 2e-3,
            face_width_m: 20e-3,
            pressure_angle_deg: 20.0,
            addendum_coefficient: 1.0,
            clearance_coefficient: 0.25,
            fillet_radius_coefficient: 0.38,
            driver_bore_radius_m: 10e-3,
            driven_bore_radius_m: 10e-3,
            root_model: RootModel::FilletFoundation,
        }
    }
}

impl GearPairParams {
    /// Teeth of one gear.
    pub fn teeth(&self, side: GearSide) -> u32 {
        match side {
            GearSide::Driver => self.driver_teeth,
            GearSide::Driven => self.driven_teeth,
        }
    }

    /// Bore radius of one gear.
    pub fn bore_radius_m(&self, side: GearSide) -> f64 {
        match side {
            GearSide::Driver => self.driver_bore_radius_m,
            GearSide::Driven => self.driven_bore_radius_m,
        }
    }

    /// Checks ranges; the geometric consequences (contact ratio > 1, bore inside the root
    /// circle) are checked when the geometry is built.
    pub fn validate(&self) -> Result<(), PhysicsError> {
        for (field, teeth) in [
            ("driver_teeth", self.driver_teeth),
            ("driven_teeth", self.driven_teeth),
        ] {
            if !(12..=400).contains(&teeth) {
                return Err(PhysicsError::OutOfRange {
                    field,
                    value: f64::from(teeth),
                    expected: "12..=400 teeth (fewer than ~17 undercut; the model has no undercut)",
                });
            }
        }
        check_range("module_m", self.module_m, 1e-4, 0.1, "0.0001..0.1 m")?;
        check_range("face_width_m", self.face_width_m, 1e-4, 1.0, "0.0001..1 m")?;
        check_range(
            "pressure_angle_deg",
            self.pressure_angle_deg,
            10.0,
            35.0,
            "10..35 deg",
        )?;
        check_range(
            "addendum_coefficient",
            self.addendum_coefficient,
            0.5,
            1.5,
            "0.5..1.5",
        )?;
        check_range(
            "clearance_coefficient",
            self.clearance_coefficient,
            0.0,
            0.5,
            "0..0.5",
        )?;
        check_range(
            "fillet_radius_coefficient",
            self.fillet_radius_coefficient,
            0.0,
            0.5,
            "0..0.5",
        )?;
        check_range(
            "driver_bore_radius_m",
            self.driver_bore_radius_m,
            1e-4,
            10.0,
            "0.0001..10 m (and inside the root circle)",
        )?;
        check_range(
            "driven_bore_radius_m",
            self.driven_bore_radius_m,
            1e-4,
            10.0,
            "0.0001..10 m (and inside the root circle)",
        )?;
        Ok(())
    }
}

/// Elastic material of both gears.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MaterialParams {
    /// Young's modulus in Pa (default: 200e9, steel; the seed's "2 x 10^5" is in MPa).
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio (default: 0.3).
    pub poisson_ratio: f64,
}

impl Default for MaterialParams {
    fn default() -> Self {
        Self {
            youngs_modulus_pa: 200e9,
            poisson_ratio: 0.3,
        }
    }
}

impl MaterialParams {
    /// Shear modulus G = E / (2 (1 + nu)).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Checks ranges.
    pub fn validate(&self) -> Result<(), PhysicsError> {
        check_range(
            "youngs_modulus_pa",
            self.youngs_modulus_pa,
            1e9,
            1e12,
            "1e9..1e12 Pa",
        )?;
        check_range("poisson_ratio", self.poisson_ratio, 0.0, 0.499, "0..0.499")?;
        Ok(())
    }
}

/// A straight root crack on one tooth (Tian 2004 / Chaari et al. 2009).
///
/// The crack starts at the root of the modelled cantilever on the tension side and runs at
/// `angle_deg` to the tooth centre line. Its depth may vary across the face width: the face is
/// cut into `depth_profile_m.len()` strips of equal width that act in parallel, strip `i` having
/// crack depth `depth_profile_m[i]` (strip 0 at one face end). A uniform crack is one strip.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ToothCrack {
    /// The gear that carries the cracked tooth.
    pub gear: GearSide,
    /// Index of the cracked tooth on that gear, 0-based; tooth 0 meets driver tooth 0 in pair 0.
    pub tooth: u32,
    /// Crack inclination to the tooth centre line in degrees.
    pub angle_deg: f64,
    /// Crack depth q0 of each face-width strip in metres (one entry: uniform crack).
    pub depth_profile_m: Vec<f64>,
}

impl ToothCrack {
    /// A crack of the same depth across the whole face width.
    pub fn uniform(gear: GearSide, tooth: u32, depth_m: f64, angle_deg: f64) -> Self {
        Self {
            gear,
            tooth,
            angle_deg,
            depth_profile_m: vec![depth_m],
        }
    }

    /// The deepest point of the crack front.
    pub fn max_depth_m(&self) -> f64 {
        self.depth_profile_m.iter().copied().fold(0.0, f64::max)
    }

    /// True when no strip is cracked.
    pub fn is_healthy(&self) -> bool {
        self.depth_profile_m.iter().all(|&q| q == 0.0)
    }
}

fn check_range(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    expected: &'static str,
) -> Result<(), PhysicsError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(PhysicsError::OutOfRange {
            field,
            value,
            expected,
        })
    }
}
