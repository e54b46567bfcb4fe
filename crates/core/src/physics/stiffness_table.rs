//! The mesh stiffness over one revolution of the cracked gear (or the period of all faulty
//! teeth), sampled in driver angle.

use super::involute::tooth_of_pair;
use super::mesh_stiffness::{MeshStiffness, PairStiffness};
use super::params::GearSide;

/// One sample of the revolution table.
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessRow {
    /// Driver angle from the instant the reference (cracked) tooth's pair enters contact, deg.
    pub driver_angle_deg: f64,
    /// Total mesh stiffness (N/m).
    pub k_mesh_n_per_m: f64,
    /// The same instant for the healthy pair (N/m).
    pub k_mesh_healthy_n_per_m: f64,
    /// Pairs in contact (1 or 2).
    pub pairs_in_contact: usize,
    /// The reference tooth's pair, when it is in contact.
    pub cracked_pair: Option<PairStiffness>,
    /// The pair of each fault's tooth (in [`MeshStiffness::faults`] order), when in contact.
    pub fault_pairs: Vec<Option<PairStiffness>>,
}

/// A revolution table and its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessTable {
    /// Rows at `step_deg` from 0 up to (not including) `period_deg`.
    pub rows: Vec<StiffnessRow>,
    /// Driver angle of one period (one revolution of the cracked gear), deg.
    pub period_deg: f64,
    /// Which tooth is the reference.
    pub reference_tooth: (GearSide, u32),
}

/// Samples `engine` (and `healthy`, the same pair without cracks) over one period at
/// `step_deg` of driver angle. `step_deg` must be positive and at most the period.
pub fn revolution_table(
    engine: &MeshStiffness,
    healthy: &MeshStiffness,
    step_deg: f64,
) -> StiffnessTable {
    let geometry = engine.geometry();
    let cycle_deg = geometry.mesh_angle_rad().to_degrees();
    let period_deg = cycle_deg * engine.period_mesh_cycles() as f64;
    let start_rad = engine.reference_pair_index() as f64 * geometry.mesh_angle_rad();
    let count = ((period_deg / step_deg) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let (reference_gear, reference_tooth) = engine.reference_tooth();
    let reference_teeth = geometry.gear(reference_gear).teeth;
    let faults: Vec<(GearSide, u32)> = engine.faults().map(|f| (f.gear, f.tooth)).collect();
    let rows = (0..count)
        .map(|i| {
            let angle_deg = i as f64 * step_deg;
            let theta = start_rad + angle_deg.to_radians();
            let contact = engine.contact_at(theta);
            let healthy_contact = healthy.contact_at(theta);
            let cracked_pair = (0..contact.count)
                .find(|&p| tooth_of_pair(contact.pair_index[p], reference_teeth) == reference_tooth)
                .map(|p| engine.pair_breakdown(contact.pair_index[p], contact.position_m[p]));
            let fault_pairs = faults
                .iter()
                .map(|&(gear, tooth)| {
                    let teeth = geometry.gear(gear).teeth;
                    (0..contact.count)
                        .find(|&p| tooth_of_pair(contact.pair_index[p], teeth) == tooth)
                        .map(|p| {
                            engine.pair_breakdown(contact.pair_index[p], contact.position_m[p])
                        })
                })
                .collect();
            StiffnessRow {
                driver_angle_deg: angle_deg,
                k_mesh_n_per_m: contact.stiffness_n_per_m,
                k_mesh_healthy_n_per_m: healthy_contact.stiffness_n_per_m,
                pairs_in_contact: contact.count,
                cracked_pair,
                fault_pairs,
            }
        })
        .collect();
    StiffnessTable {
        rows,
        period_deg,
        reference_tooth: engine.reference_tooth(),
    }
}
