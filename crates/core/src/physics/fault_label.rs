//! The ground truth of the faults in effect, one flat record per fault: which kind, which
//! gear, which tooth, how severe. The node's `ground_truth` (`gearbox_sim/GearFault`) and the
//! dataset labels are both made from it, so they always agree with what the engine simulates.
//!
//! A fault of a whole gear (eccentricity, run-out) is one more record with `tooth: None` and
//! its `amplitude_m` / `phase_rad`; tooth faults leave those at 0.

use super::mesh_stiffness::MeshStiffness;
use super::params::GearSide;
use super::tooth_fault::{FaultKind, ToothFault};

/// The kinds of fault a label can name, in label order (the crack first).
pub const FAULT_KINDS: [&str; 5] = ["crack", "spall", "pitting", "chip", "missing_tooth"];

/// One active fault (non-zero severity) as a label.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultLabel {
    /// One of [`FAULT_KINDS`] (or a gear-level kind such as `eccentricity`).
    pub kind: &'static str,
    /// The gear that carries it.
    pub gear: GearSide,
    /// The faulty tooth (0-based); `None` for a fault of the whole gear.
    pub tooth: Option<u32>,
    /// Depth, m: the crack at its deepest point, the spall, each pit; 0 otherwise.
    pub depth_m: f64,
    /// Length, m: the spall along the profile, the chip down from the tip, the largest pit
    /// radius; 0 otherwise.
    pub length_m: f64,
    /// Width across the face, m: the spall, the chip; 0 otherwise.
    pub width_m: f64,
    /// Number of pits (pitting), 0 otherwise.
    pub count: u32,
    /// Amplitude of a gear-level fault (e.g. eccentricity), m; 0 for tooth faults.
    pub amplitude_m: f64,
    /// Phase of a gear-level fault, rad; 0 for tooth faults.
    pub phase_rad: f64,
}

impl FaultLabel {
    fn tooth(kind: &'static str, gear: GearSide, tooth: u32) -> Self {
        Self {
            kind,
            gear,
            tooth: Some(tooth),
            depth_m: 0.0,
            length_m: 0.0,
            width_m: 0.0,
            count: 0,
            amplitude_m: 0.0,
            phase_rad: 0.0,
        }
    }

    /// The label of a tooth fault (any severity; see [`ToothFault::is_healthy`]).
    pub fn of_fault(fault: &ToothFault) -> Self {
        let base = Self::tooth(fault.kind.as_str(), fault.gear, fault.tooth);
        match &fault.kind {
            FaultKind::Spall(s) => Self {
                depth_m: s.depth_m,
                length_m: s.length_m,
                width_m: s.width_m,
                ..base
            },
            FaultKind::Pitting(p) => Self {
                depth_m: p.depth_m,
                length_m: p.max_radius_m,
                count: p.count,
                ..base
            },
            FaultKind::Chip(c) => Self {
                length_m: c.length_m,
                width_m: c.width_m,
                ..base
            },
            FaultKind::Missing => base,
        }
    }
}

/// The faults in effect in `mesh`: its cracks of depth > 0, then its other faults (zero
/// severity is healthy and is not listed), each in the engine's order.
pub fn active_fault_labels(mesh: &MeshStiffness) -> Vec<FaultLabel> {
    let cracks = mesh
        .cracks()
        .filter(|c| c.max_depth_m() > 0.0)
        .map(|c| FaultLabel {
            depth_m: c.max_depth_m(),
            ..FaultLabel::tooth("crack", c.gear, c.tooth)
        });
    let others = mesh
        .faults()
        .filter(|f| !f.is_healthy())
        .map(FaultLabel::of_fault);
    cracks.chain(others).collect()
}
