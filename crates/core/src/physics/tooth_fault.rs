//! Faults of one tooth besides the root crack: spall, pitting, chipping (tooth breakage), a
//! missing tooth (docs/design/faults.md).
//!
//! Each surface or volume fault is, in every section of the tooth's cantilever and on the
//! contact line, a strip of material removed from the loaded flank: over a length `l` of the
//! face width, to a depth `d` below the flank (`d` = the whole thickness for a chip). The
//! potential-energy integrals then use that section's area and second moment about its own
//! (shifted) neutral axis, and the Hertz term the remaining contact width (faults.md, "Where
//! faults enter"). Positions on the flank are measured by the involute arc length from the base
//! circle, `s = (r^2 - r_b^2) / (2 r_b)`, so that a pit is a circle on the developed flank.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::PhysicsError;
use super::involute::{GearGeometry, PairGeometry};
use super::params::GearSide;

/// A rectangular spall on the loaded flank (Chaari, Baccar, Abbes, Haddar 2008).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Spall {
    /// Radial offset of the spall's centre from the pitch circle on the flank, m (+ toward the tip).
    pub center_offset_m: f64,
    /// Extent along the profile (involute arc length), m.
    pub length_m: f64,
    /// Extent across the face width, m.
    pub width_m: f64,
    /// Offset of the spall's centre across the face from mid-face, m.
    pub face_offset_m: f64,
    /// Depth below the flank, m (0: healthy).
    pub depth_m: f64,
}

/// A seeded field of circular flat-bottomed pits on the loaded flank.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pitting {
    /// Number of pits (0: healthy).
    pub count: u32,
    /// Smallest pit radius on the flank, m.
    pub min_radius_m: f64,
    /// Largest pit radius on the flank, m.
    pub max_radius_m: f64,
    /// Depth of every pit below the flank, m.
    pub depth_m: f64,
    /// Radial offsets from the pitch circle of the band the pit centres fall in, m: (from, to).
    pub region_offset_m: (f64, f64),
    /// Seed of the pit field (same seed, same pits; more pits add to the same field).
    pub seed: u64,
}

/// A chip at the tip corner (tooth breakage): over `length_m` radially down from the tip circle
/// the face width falls linearly to `W - width_m` at the tip (PHM-BGU's breakage profile).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Chip {
    /// Radial extent from the tip circle, m (0: healthy).
    pub length_m: f64,
    /// Face width removed at the tip, m (up to the whole face width: the tip broken off).
    pub width_m: f64,
}

/// What is wrong with one tooth.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// A rectangular spall.
    Spall(Spall),
    /// A field of pits.
    Pitting(Pitting),
    /// A chip from the tip corner.
    Chip(Chip),
    /// The tooth is gone: its pair carries nothing while it would be in contact.
    Missing,
}

impl FaultKind {
    /// The name used in parameters, labels and the stiffness breakdown.
    pub fn as_str(&self) -> &'static str {
        match self {
            FaultKind::Spall(_) => "spall",
            FaultKind::Pitting(_) => "pitting",
            FaultKind::Chip(_) => "chip",
            FaultKind::Missing => "missing_tooth",
        }
    }
}

/// A fault on one tooth of one gear.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ToothFault {
    /// The gear that carries the faulty tooth.
    pub gear: GearSide,
    /// Index of the faulty tooth on that gear, 0-based (as for cracks).
    pub tooth: u32,
    /// The fault.
    pub kind: FaultKind,
}

impl ToothFault {
    /// True when the fault removes nothing (zero severity): the tooth is exactly healthy.
    pub fn is_healthy(&self) -> bool {
        match &self.kind {
            FaultKind::Spall(s) => s.depth_m == 0.0 || s.length_m == 0.0 || s.width_m == 0.0,
            FaultKind::Pitting(p) => p.count == 0 || p.depth_m == 0.0 || p.max_radius_m == 0.0,
            FaultKind::Chip(c) => c.length_m == 0.0 || c.width_m == 0.0,
            FaultKind::Missing => false,
        }
    }
}

/// A strip removed from a section or from the contact line: face length and depth (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RemovedStrip {
    pub length_m: f64,
    /// Depth below the loaded flank; `f64::INFINITY` for the whole thickness.
    pub depth_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Pit {
    profile_m: f64,
    face_m: f64,
    radius_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum Shape {
    /// Rectangle in (profile arc length, face position).
    Rectangle {
        profile_m: (f64, f64),
        face_m: (f64, f64),
        depth_m: f64,
    },
    Pits {
        pits: Vec<Pit>,
        depth_m: f64,
    },
    Chip {
        start_radius_m: f64,
        length_m: f64,
        width_m: f64,
    },
}

/// A fault resolved on its gear's geometry: what it removes where.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FlankDamage {
    shape: Shape,
    base_radius_m: f64,
    face_width_m: f64,
}

/// Involute arc length from the base circle at radius `r`.
fn profile_at_radius(base_radius_m: f64, radius_m: f64) -> f64 {
    (radius_m * radius_m - base_radius_m * base_radius_m) / (2.0 * base_radius_m)
}

impl FlankDamage {
    /// Resolves `fault` (not `Missing`, not healthy) on `gear`; checks it fits on the tooth.
    pub fn new(
        fault: &ToothFault,
        gear: &GearGeometry,
        face_width_m: f64,
    ) -> Result<Self, PhysicsError> {
        let invalid = |what: String| {
            PhysicsError::InvalidFault(format!(
                "{} on tooth {} of the {} gear: {what}",
                fault.kind.as_str(),
                fault.tooth,
                fault.gear.as_str()
            ))
        };
        let finite_non_negative = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(format!(
                    "{name} = {v} must be a finite length >= 0"
                )))
            }
        };
        let r_b = gear.base_radius_m;
        let flank_from = 0.0;
        let flank_to = profile_at_radius(r_b, gear.tip_radius_m);
        // Surface faults must stay shallower than half the thinnest (tip) section, so that a
        // section keeps material behind the strip.
        let depth_limit = gear.tip_half_thickness_m();
        let shape = match &fault.kind {
            FaultKind::Spall(s) => {
                for (name, v) in [
                    ("length_m", s.length_m),
                    ("width_m", s.width_m),
                    ("depth_m", s.depth_m),
                ] {
                    finite_non_negative(name, v)?;
                }
                let centre = profile_at_radius(r_b, gear.pitch_radius_m + s.center_offset_m);
                let profile = (centre - 0.5 * s.length_m, centre + 0.5 * s.length_m);
                if !(profile.0 >= flank_from && profile.1 <= flank_to) {
                    return Err(invalid(format!(
                        "it spans profile {:.6}..{:.6} m from the base circle, outside the flank 0..{flank_to:.6} m (move center_offset_m or shorten length_m)",
                        profile.0, profile.1
                    )));
                }
                let face = (
                    0.5 * face_width_m + s.face_offset_m - 0.5 * s.width_m,
                    0.5 * face_width_m + s.face_offset_m + 0.5 * s.width_m,
                );
                if !(face.0 >= -1e-12 && face.1 <= face_width_m + 1e-12) {
                    return Err(invalid(format!(
                        "it spans {:.6}..{:.6} m across a face of {face_width_m} m",
                        face.0, face.1
                    )));
                }
                if s.depth_m >= depth_limit {
                    return Err(invalid(format!(
                        "depth {} m must be below the tip half thickness {depth_limit:.6} m",
                        s.depth_m
                    )));
                }
                Shape::Rectangle {
                    profile_m: profile,
                    face_m: (face.0.max(0.0), face.1.min(face_width_m)),
                    depth_m: s.depth_m,
                }
            }
            FaultKind::Pitting(p) => {
                for (name, v) in [
                    ("min_radius_m", p.min_radius_m),
                    ("max_radius_m", p.max_radius_m),
                    ("depth_m", p.depth_m),
                ] {
                    finite_non_negative(name, v)?;
                }
                if p.min_radius_m > p.max_radius_m {
                    return Err(invalid(format!(
                        "min_radius_m {} > max_radius_m {}",
                        p.min_radius_m, p.max_radius_m
                    )));
                }
                if 2.0 * p.max_radius_m >= face_width_m {
                    return Err(invalid(format!(
                        "max_radius_m {} m: a pit must fit across the face ({face_width_m} m)",
                        p.max_radius_m
                    )));
                }
                if p.depth_m >= depth_limit {
                    return Err(invalid(format!(
                        "depth {} m must be below the tip half thickness {depth_limit:.6} m",
                        p.depth_m
                    )));
                }
                if p.count > 10_000 {
                    return Err(invalid(format!("{} pits; give at most 10000", p.count)));
                }
                let (lo, hi) = p.region_offset_m;
                let region = (
                    profile_at_radius(r_b, gear.pitch_radius_m + lo.min(hi)),
                    profile_at_radius(r_b, gear.pitch_radius_m + lo.max(hi)),
                );
                // The whole pit stays on the flank: centres at least one radius from its ends.
                let region = (
                    region.0.max(flank_from + p.max_radius_m),
                    region.1.min(flank_to - p.max_radius_m),
                );
                if !(lo.is_finite() && hi.is_finite() && region.0 <= region.1) {
                    return Err(invalid(format!(
                        "the region {lo}..{hi} m about the pitch circle leaves no room for pits of radius {} m on the flank",
                        p.max_radius_m
                    )));
                }
                // Draw centre and radius fraction per pit in sequence: n + 1 pits are the n pits
                // of the same seed and one more; a larger radius range grows every pit.
                let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
                let pits = (0..p.count)
                    .map(|_| {
                        let profile: f64 = rng.random();
                        let face: f64 = rng.random();
                        let size: f64 = rng.random();
                        let radius = p.min_radius_m + size * (p.max_radius_m - p.min_radius_m);
                        Pit {
                            profile_m: region.0 + profile * (region.1 - region.0),
                            face_m: p.max_radius_m + face * (face_width_m - 2.0 * p.max_radius_m),
                            radius_m: radius,
                        }
                    })
                    .collect();
                Shape::Pits {
                    pits,
                    depth_m: p.depth_m,
                }
            }
            FaultKind::Chip(c) => {
                finite_non_negative("length_m", c.length_m)?;
                finite_non_negative("width_m", c.width_m)?;
                let start = gear.tip_radius_m - c.length_m;
                if start <= r_b {
                    return Err(invalid(format!(
                        "length {} m reaches below the base circle ({:.6} m from the tip)",
                        c.length_m,
                        gear.tip_radius_m - r_b
                    )));
                }
                if c.width_m > face_width_m {
                    return Err(invalid(format!(
                        "width {} m is more than the face width {face_width_m} m",
                        c.width_m
                    )));
                }
                Shape::Chip {
                    start_radius_m: start,
                    length_m: c.length_m,
                    width_m: c.width_m,
                }
            }
            FaultKind::Missing => {
                return Err(invalid("a missing tooth has no sections".into()));
            }
        };
        Ok(Self {
            shape,
            base_radius_m: r_b,
            face_width_m,
        })
    }

    /// Roll distance `r_b lambda` (lambda = tan of the profile angle) -> arc length and radius.
    #[inline]
    fn flank_point(&self, roll_m: f64) -> (f64, f64) {
        let r_b = self.base_radius_m;
        let profile = roll_m * roll_m / (2.0 * r_b);
        (profile, (r_b * r_b + roll_m * roll_m).sqrt())
    }

    /// The strip removed from the section through the flank point at roll distance `roll_m`
    /// (and from the contact line when the contact is there). Zero length where untouched.
    #[inline]
    pub fn removed_at(&self, roll_m: f64) -> RemovedStrip {
        let (profile, radius) = self.flank_point(roll_m);
        match &self.shape {
            Shape::Rectangle {
                profile_m,
                face_m,
                depth_m,
            } => RemovedStrip {
                length_m: if profile >= profile_m.0 && profile < profile_m.1 {
                    face_m.1 - face_m.0
                } else {
                    0.0
                },
                depth_m: *depth_m,
            },
            Shape::Pits { pits, depth_m } => {
                let mut chords = Vec::new();
                self.pit_chords(pits, profile, &mut chords);
                RemovedStrip {
                    length_m: union_length(&mut chords),
                    depth_m: *depth_m,
                }
            }
            Shape::Chip {
                start_radius_m,
                length_m,
                width_m,
            } => RemovedStrip {
                length_m: if radius > *start_radius_m {
                    (width_m * (radius - start_radius_m) / length_m).min(*width_m)
                } else {
                    0.0
                },
                depth_m: f64::INFINITY,
            },
        }
    }

    fn pit_chords(&self, pits: &[Pit], profile: f64, out: &mut Vec<(f64, f64)>) {
        for pit in pits {
            let d = profile - pit.profile_m;
            let half_sq = pit.radius_m * pit.radius_m - d * d;
            if half_sq > 0.0 {
                let half = half_sq.sqrt();
                out.push((pit.face_m - half, pit.face_m + half));
            }
        }
    }

    /// Pushes the face intervals missing from the contact line at roll distance `roll_m`.
    pub fn contact_gaps(&self, roll_m: f64, out: &mut Vec<(f64, f64)>) {
        let (profile, _) = self.flank_point(roll_m);
        match &self.shape {
            Shape::Rectangle {
                profile_m, face_m, ..
            } => {
                if profile >= profile_m.0 && profile < profile_m.1 {
                    out.push(*face_m);
                }
            }
            Shape::Pits { pits, .. } => self.pit_chords(pits, profile, out),
            Shape::Chip { .. } => {
                let strip = self.removed_at(roll_m);
                if strip.length_m > 0.0 {
                    out.push((0.0, strip.length_m));
                }
            }
        }
    }

    /// Roll distances where a section's properties jump or kink (the integrals' panel breaks).
    pub fn breaks_roll_m(&self) -> Vec<f64> {
        let r_b = self.base_radius_m;
        let roll_of_profile = |s: f64| (2.0 * r_b * s.max(0.0)).sqrt();
        match &self.shape {
            Shape::Rectangle { profile_m, .. } => {
                vec![roll_of_profile(profile_m.0), roll_of_profile(profile_m.1)]
            }
            Shape::Pits { pits, .. } => pits
                .iter()
                .flat_map(|p| {
                    [
                        roll_of_profile(p.profile_m - p.radius_m),
                        roll_of_profile(p.profile_m + p.radius_m),
                    ]
                })
                .collect(),
            Shape::Chip { start_radius_m, .. } => {
                vec![(start_radius_m * start_radius_m - r_b * r_b).sqrt()]
            }
        }
    }

    /// Roll distances where the contact width jumps (the spall's edges): the dynamics splits
    /// its steps there.
    pub fn contact_jumps_roll_m(&self) -> Vec<f64> {
        match &self.shape {
            Shape::Rectangle { .. } => self.breaks_roll_m(),
            _ => Vec::new(),
        }
    }

    /// Area and second moment per unit face width `(A / W, I / W)` of a section of full
    /// thickness `thickness_m` with `strip` removed from the loaded flank.
    ///
    /// The section is the `H x W` rectangle less an `l x d` rectangle at one face: with `u` the
    /// distance from that face, `A = H W - l d`, its centroid `u_c = (W H^2 - l d^2) / (2 A)`,
    /// and `I = W H^3 / 3 - l d^3 / 3 - A u_c^2` about the centroid. The form printed by
    /// Chaari et al. 2008, `(2/3) h^3 L - h_s^3 l_s / 12`, keeps the strip's own moment but
    /// drops its parallel-axis term and the shift of the neutral axis (docs/design/faults.md).
    #[inline]
    pub fn section_per_width(&self, thickness_m: f64, strip: RemovedStrip) -> (f64, f64) {
        let w = self.face_width_m;
        let h = thickness_m;
        let l = strip.length_m;
        let d = strip.depth_m.min(h);
        let area = h * w - l * d;
        let centroid = (w * h * h - l * d * d) / (2.0 * area);
        let inertia = (w * h * h * h - l * d * d * d) / 3.0 - area * centroid * centroid;
        (area / w, inertia / w)
    }
}

/// Checks that `fault` fits on its tooth of `geometry` (the checks of
/// [`super::MeshStiffness::set_faults`] for one fault, without building its tables).
pub fn check_fault(fault: &ToothFault, geometry: &PairGeometry) -> Result<(), PhysicsError> {
    let gear = gear_of(fault, geometry)?;
    match fault.kind {
        FaultKind::Missing => Ok(()),
        _ => FlankDamage::new(fault, gear, geometry.face_width_m).map(|_| ()),
    }
}

/// The gear that carries `fault`, when its tooth exists there.
pub(crate) fn gear_of<'a>(
    fault: &ToothFault,
    geometry: &'a PairGeometry,
) -> Result<&'a GearGeometry, PhysicsError> {
    let gear = geometry.gear(fault.gear);
    if fault.tooth >= gear.teeth {
        return Err(PhysicsError::InvalidFault(format!(
            "{} tooth {} does not exist on the {} gear ({} teeth: 0..{})",
            fault.kind.as_str(),
            fault.tooth,
            fault.gear.as_str(),
            gear.teeth,
            gear.teeth - 1
        )));
    }
    Ok(gear)
}

/// Length of the union of intervals (sorted in place).
pub(crate) fn union_length(intervals: &mut [(f64, f64)]) -> f64 {
    intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut total = 0.0;
    let mut current: Option<(f64, f64)> = None;
    for &(a, b) in intervals.iter() {
        match current {
            Some((ca, cb)) if a <= cb => current = Some((ca, cb.max(b))),
            Some((ca, cb)) => {
                total += cb - ca;
                current = Some((a, b));
            }
            None => current = Some((a, b)),
        }
    }
    if let Some((a, b)) = current {
        total += b - a;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_of_overlapping_intervals() {
        let mut v = vec![(0.0, 1.0), (0.5, 2.0), (3.0, 4.0)];
        assert!((union_length(&mut v) - 3.0).abs() < 1e-15);
        assert_eq!(union_length(&mut []), 0.0);
    }

    #[test]
    fn section_of_a_full_depth_strip_is_a_narrower_rectangle() {
        let damage = FlankDamage {
            shape: Shape::Chip {
                start_radius_m: 1.0,
                length_m: 1.0,
                width_m: 1.0,
            },
            base_radius_m: 1.0,
            face_width_m: 0.02,
        };
        let h = 0.004;
        let (a, i) = damage.section_per_width(
            h,
            RemovedStrip {
                length_m: 0.005,
                depth_m: f64::INFINITY,
            },
        );
        let w_left = 0.015;
        assert!((a - h * w_left / 0.02).abs() < 1e-15);
        assert!((i - h.powi(3) * w_left / 12.0 / 0.02).abs() < 1e-18);
        // No strip: the healthy rectangle, H^3 / 12 per width.
        let (a0, i0) = damage.section_per_width(
            h,
            RemovedStrip {
                length_m: 0.0,
                depth_m: 1e-4,
            },
        );
        assert!((a0 - h).abs() < 1e-15);
        assert!((i0 / (h.powi(3) / 12.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn shallow_strip_loses_its_parallel_axis_term() {
        // A 0.2 mm deep strip over a quarter of the face of a 4 mm thick section: the
        // parallel-axis term dominates the strip's own moment by 3 (H - d)^2 / d^2 ~ 1000x, so
        // the exact loss of I is ~ 3 l d / (W H) ~ 3.4 %, Chaari's printed form ~ 0.003 %.
        let damage = FlankDamage {
            shape: Shape::Chip {
                start_radius_m: 1.0,
                length_m: 1.0,
                width_m: 1.0,
            },
            base_radius_m: 1.0,
            face_width_m: 0.02,
        };
        let (h, w, l, d) = (0.004, 0.02, 0.005, 0.0002);
        let (_, i) = damage.section_per_width(
            h,
            RemovedStrip {
                length_m: l,
                depth_m: d,
            },
        );
        let healthy = h.powi(3) / 12.0;
        let exact_loss = 1.0 - i / healthy;
        let printed_loss = (l * d.powi(3) / 12.0) / w / healthy;
        assert!(
            (0.030..0.038).contains(&exact_loss),
            "exact loss {exact_loss}"
        );
        assert!(printed_loss < 1e-4, "printed loss {printed_loss}");
    }
}
