//! Time-varying mesh stiffness of the (cracked) gear pair (docs/design/physics.md sections 2 and 3).
//!
//! `1/k_pair(s) = 1/k_h + sum over both teeth (1/k_b + 1/k_s + 1/k_a + 1/k_f)` and the mesh
//! stiffness at driver angle `theta1` is the sum over the one or two pairs in contact. A tooth
//! whose crack depth varies across the face width is sliced into strips of equal width that act
//! in parallel (the slicing of Chen & Shao 2011): its beam stiffness (bending, shear and axial in
//! series) is the mean over the strips of the full-width beam stiffness at each strip's depth.
//! The strips are uncoupled (no shear transfer between neighbours), which over-predicts the loss
//! of a crack that is deep over a short part of the face; Hertz contact and the fillet foundation
//! act on the whole width and do not see the crack (Chaari et al. 2009, Chen & Shao 2011).

use super::PhysicsError;
use super::compliance::{
    BeamCompliance, CrackSection, FilletFoundation, GaussRule, Quadrature, SectionMoments,
    hertz_compliance_m_per_n,
};
use super::involute::{PairGeometry, tooth_of_pair};
use super::params::{GearPairParams, GearSide, MaterialParams, RootModel, ToothCrack};
use super::tooth_fault::{FaultKind, FlankDamage, ToothFault, gear_of, union_length};

/// Stiffness of the parts of one loaded tooth (N/m); the beam parts are for the full face width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothStiffness {
    /// Bending stiffness k_b (strip-averaged for a sliced crack).
    pub bending_n_per_m: f64,
    /// Shear stiffness k_s (strip-averaged for a sliced crack).
    pub shear_n_per_m: f64,
    /// Axial compression stiffness k_a (strip-averaged for a sliced crack).
    pub axial_n_per_m: f64,
    /// Beam stiffness of the tooth: bending, shear and axial in series, strips in parallel.
    pub beam_n_per_m: f64,
    /// Fillet-foundation stiffness k_f (infinite for the clamped-at-base model).
    pub foundation_n_per_m: f64,
}

/// One tooth pair in contact and its stiffness breakdown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairStiffness {
    /// Pair index `j` (pair j enters at driver angle 2 pi j / z1).
    pub pair_index: i64,
    /// Driver tooth `j mod z1`.
    pub driver_tooth: u32,
    /// Driven tooth `j mod z2`.
    pub driven_tooth: u32,
    /// Position of the contact on the line of action, from T1 (m).
    pub position_m: f64,
    /// Pair stiffness k_pair (N/m).
    pub stiffness_n_per_m: f64,
    /// Hertzian contact stiffness k_h (N/m).
    pub hertz_n_per_m: f64,
    /// The driver tooth's parts.
    pub driver: ToothStiffness,
    /// The driven tooth's parts.
    pub driven: ToothStiffness,
}

/// The pairs in contact at one instant and the total mesh stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshContact {
    /// Number of pairs in contact (1 or 2).
    pub count: usize,
    /// Pair indices; entry 0 is the newest pair (entered last).
    pub pair_index: [i64; 2],
    /// LOA positions of the pairs (m).
    pub position_m: [f64; 2],
    /// Pair stiffnesses (N/m).
    pub pair_stiffness_n_per_m: [f64; 2],
    /// Total mesh stiffness k_m (N/m).
    pub stiffness_n_per_m: f64,
}

/// A tooth with a spall, pits, a chip, or missing (`damage` and `sections` are `None`).
#[derive(Debug, Clone)]
struct FaultyTooth {
    fault: ToothFault,
    damage: Option<FlankDamage>,
    sections: Option<SectionMoments>,
    table: Option<ComplianceTable>,
}

#[derive(Debug, Clone)]
struct CrackedTooth {
    crack: ToothCrack,
    /// One section table per face-width strip.
    strips: Vec<SectionMoments>,
    /// Tooth compliance on the LOA grid, when the engine is tabulated.
    table: Option<ComplianceTable>,
}

/// A tooth's compliance (beam + foundation, m/N) over the path of contact, on uniform grids
/// read by 4-point Lagrange interpolation. The dynamics evaluates the stiffness millions of
/// times per simulated second; this makes each evaluation a few multiplications instead of a
/// partial quadrature. A cracked tooth's compliance has kinks where the load passes the ends of
/// the cracked region; the table is split there (each piece its own grid, stencils one-sided at
/// piece ends), so the interpolation stays ~1e-12 from the quadrature (test
/// `tabulated_stiffness_matches_exact`).
#[derive(Debug, Clone)]
struct ComplianceTable {
    /// Upper LOA limits of the pieces but the last, increasing.
    splits_m: Vec<f64>,
    pieces: Vec<TablePiece>,
}

#[derive(Debug, Clone)]
struct TablePiece {
    start_m: f64,
    inverse_step_per_m: f64,
    values: Vec<f64>,
}

impl TablePiece {
    fn build(from_m: f64, to_m: f64, intervals: usize, compliance: &impl Fn(f64) -> f64) -> Self {
        let step = (to_m - from_m) / intervals as f64;
        let values = (0..=intervals)
            .map(|i| {
                compliance(if i == intervals {
                    to_m
                } else {
                    from_m + i as f64 * step
                })
            })
            .collect();
        Self {
            start_m: from_m,
            inverse_step_per_m: 1.0 / step,
            values,
        }
    }

    #[inline]
    fn at(&self, position_m: f64) -> f64 {
        let x = (position_m - self.start_m) * self.inverse_step_per_m;
        let last = self.values.len() - 3;
        let i = (x.floor() as isize).clamp(1, last as isize) as usize;
        let t = x - i as f64;
        let [a, b, c, d] = [
            self.values[i - 1],
            self.values[i],
            self.values[i + 1],
            self.values[i + 2],
        ];
        // Cubic Lagrange through nodes -1, 0, 1, 2 (t may leave [0, 1] at the piece ends).
        let (tm1, tp1, tm2) = (t - 1.0, t + 1.0, t - 2.0);
        -a * t * tm1 * tm2 / 6.0 + b * tp1 * tm1 * tm2 / 2.0 - c * tp1 * t * tm2 / 2.0
            + d * tp1 * t * tm1 / 6.0
    }
}

impl ComplianceTable {
    /// Intervals over the whole path of contact (shared among the pieces by length, at least 8
    /// each).
    const INTERVALS: usize = 1024;

    fn build(from_m: f64, to_m: f64, kinks_m: &[f64], compliance: impl Fn(f64) -> f64) -> Self {
        let mut edges: Vec<f64> = kinks_m
            .iter()
            .copied()
            .filter(|&k| k > from_m + 1e-9 && k < to_m - 1e-9)
            .collect();
        edges.sort_by(f64::total_cmp);
        edges.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let mut bounds = vec![from_m];
        bounds.extend(&edges);
        bounds.push(to_m);
        let pieces = bounds
            .windows(2)
            .map(|w| {
                let share = (w[1] - w[0]) / (to_m - from_m);
                let intervals = ((Self::INTERVALS as f64 * share).ceil() as usize).max(8);
                TablePiece::build(w[0], w[1], intervals, &compliance)
            })
            .collect();
        Self {
            splits_m: edges,
            pieces,
        }
    }

    #[inline]
    fn at(&self, position_m: f64) -> f64 {
        let piece = self.splits_m.partition_point(|&split| split <= position_m);
        self.pieces[piece].at(position_m)
    }
}

/// The mesh-stiffness engine of one gear pair with its cracks.
#[derive(Debug, Clone)]
pub struct MeshStiffness {
    geometry: PairGeometry,
    material: MaterialParams,
    quadrature: Quadrature,
    hertz_compliance_m_per_n: f64,
    /// Healthy section tables: [driver, driven].
    healthy: [SectionMoments; 2],
    /// Fillet foundations: [driver, driven]; `None` for the clamped-at-base model.
    foundation: [Option<FilletFoundation>; 2],
    cracks: Vec<CrackedTooth>,
    /// Teeth with other faults (none of zero severity: those are exactly healthy).
    faults: Vec<FaultyTooth>,
    /// The tooth whose pair's entry into contact is angle 0 of a revolution table.
    reference: (GearSide, u32),
    /// Healthy tooth compliances on the LOA grid ([driver, driven]), when tabulated.
    healthy_tables: Option<[ComplianceTable; 2]>,
}

impl MeshStiffness {
    /// Builds the engine. `cracks` may be empty (healthy pair); the first crack's tooth is the
    /// reference tooth of revolution tables (else driven tooth 0).
    pub fn new(
        params: &GearPairParams,
        material: &MaterialParams,
        cracks: &[ToothCrack],
        quadrature: Quadrature,
    ) -> Result<Self, PhysicsError> {
        material.validate()?;
        let geometry = PairGeometry::new(params)?;
        let healthy = [
            SectionMoments::new(&geometry.driver, None, quadrature),
            SectionMoments::new(&geometry.driven, None, quadrature),
        ];
        let foundation = match params.root_model {
            RootModel::FilletFoundation => [
                Some(FilletFoundation::new(&geometry.driver)),
                Some(FilletFoundation::new(&geometry.driven)),
            ],
            RootModel::ClampedAtBase => [None, None],
        };
        let hertz_compliance_m_per_n = hertz_compliance_m_per_n(material, params.face_width_m);
        let mut engine = Self {
            geometry,
            material: material.clone(),
            quadrature,
            hertz_compliance_m_per_n,
            healthy,
            foundation,
            cracks: Vec::new(),
            faults: Vec::new(),
            reference: (GearSide::Driven, 0),
            healthy_tables: None,
        };
        engine.set_cracks(cracks)?;
        Ok(engine)
    }

    /// Tabulates every tooth's compliance over the path of contact (and every crack set later),
    /// so that [`Self::pair_stiffness_n_per_m`] interpolates instead of integrating: what the
    /// dynamics wants. The stiffness tables of the CLI stay exact (untabulated).
    pub fn tabulate(&mut self) {
        let tables = [GearSide::Driver, GearSide::Driven].map(|side| {
            self.build_table(&[], |s| self.exact_tooth_compliance_m_per_n(side, None, s))
        });
        self.healthy_tables = Some(tables);
        let mut cracks = std::mem::take(&mut self.cracks);
        for cracked in &mut cracks {
            cracked.table = Some(self.cracked_table(cracked));
        }
        self.cracks = cracks;
        let mut faults = std::mem::take(&mut self.faults);
        for faulty in &mut faults {
            faulty.table = self.faulty_table(faulty);
        }
        self.faults = faults;
    }

    fn faulty_table(&self, faulty: &FaultyTooth) -> Option<ComplianceTable> {
        let (damage, _) = faulty.damage.as_ref().zip(faulty.sections.as_ref())?;
        let side = faulty.fault.gear;
        let kinks_m: Vec<f64> = damage
            .breaks_roll_m()
            .into_iter()
            .map(|roll| self.position_of_roll_m(side, roll))
            .collect();
        Some(self.build_table(&kinks_m, |s| {
            self.exact_faulty_compliance_m_per_n(side, faulty, s)
        }))
    }

    /// LOA position at which the tooth of `side` is loaded at roll distance `roll_m` from its
    /// base circle's tangent point.
    fn position_of_roll_m(&self, side: GearSide, roll_m: f64) -> f64 {
        match side {
            GearSide::Driver => roll_m,
            GearSide::Driven => self.geometry.line_of_action_m - roll_m,
        }
    }

    /// Roll distance of the contact on the tooth of `side` at LOA position `position_m`.
    #[inline]
    fn roll_of_position_m(&self, side: GearSide, position_m: f64) -> f64 {
        match side {
            GearSide::Driver => position_m,
            GearSide::Driven => self.geometry.line_of_action_m - position_m,
        }
    }

    /// Replaces the faults other than cracks (spall, pitting, chip, missing tooth). Faults of
    /// zero severity are dropped: the tooth is then exactly healthy. A tooth carries one fault
    /// (a crack of depth > 0 counts). On error the old faults stay in effect.
    pub fn set_faults(&mut self, faults: &[ToothFault]) -> Result<(), PhysicsError> {
        let mut built = Vec::with_capacity(faults.len());
        for (index, fault) in faults.iter().enumerate() {
            let gear = gear_of(fault, &self.geometry)?;
            if faults[..index]
                .iter()
                .any(|f| f.gear == fault.gear && f.tooth == fault.tooth && !f.is_healthy())
                && !fault.is_healthy()
            {
                return Err(PhysicsError::InvalidFault(format!(
                    "tooth {} of the {} gear carries two faults; give each fault its own tooth",
                    fault.tooth,
                    fault.gear.as_str()
                )));
            }
            if !fault.is_healthy()
                && self.cracks.iter().any(|c| {
                    c.crack.gear == fault.gear
                        && c.crack.tooth == fault.tooth
                        && !c.crack.is_healthy()
                })
            {
                return Err(PhysicsError::InvalidFault(format!(
                    "tooth {} of the {} gear is cracked; a {} needs another tooth",
                    fault.tooth,
                    fault.gear.as_str(),
                    fault.kind.as_str()
                )));
            }
            let damage = match &fault.kind {
                FaultKind::Missing => None,
                _ => Some(FlankDamage::new(fault, gear, self.geometry.face_width_m)?),
            };
            if fault.is_healthy() {
                continue;
            }
            let sections = damage
                .clone()
                .map(|d| SectionMoments::with_damage(gear, d, self.quadrature));
            let mut faulty = FaultyTooth {
                fault: fault.clone(),
                damage,
                sections,
                table: None,
            };
            if self.healthy_tables.is_some() {
                faulty.table = self.faulty_table(&faulty);
            }
            built.push(faulty);
        }
        self.faults = built;
        Ok(())
    }

    /// The faults in effect (zero-severity ones dropped).
    pub fn faults(&self) -> impl Iterator<Item = &ToothFault> {
        self.faults.iter().map(|f| &f.fault)
    }

    /// LOA positions (within the path of contact) where the pair stiffness jumps because a
    /// fault's edge is passed (a spall's): the dynamics splits its steps there.
    pub fn fault_jump_positions_m(&self) -> Vec<f64> {
        let g = &self.geometry;
        self.faults
            .iter()
            .filter_map(|f| f.damage.as_ref().map(|d| (f.fault.gear, d)))
            .flat_map(|(side, d)| {
                d.contact_jumps_roll_m()
                    .into_iter()
                    .map(move |roll| (side, roll))
            })
            .map(|(side, roll)| self.position_of_roll_m(side, roll))
            .filter(|&s| s > g.contact_start_m && s < g.contact_end_m)
            .collect()
    }

    fn faulty_tooth(&self, side: GearSide, tooth: u32) -> Option<&FaultyTooth> {
        self.faults
            .iter()
            .find(|f| f.fault.gear == side && f.fault.tooth == tooth)
    }

    fn exact_faulty_compliance_m_per_n(
        &self,
        side: GearSide,
        faulty: &FaultyTooth,
        position_m: f64,
    ) -> f64 {
        let Some(sections) = &faulty.sections else {
            return f64::INFINITY;
        };
        let a1 = self.geometry.load_angle_rad(side, position_m);
        let w = self.geometry.face_width_m;
        let foundation = self.foundation[side.index()]
            .map_or(0.0, |f| f.compliance_m_per_n(a1, w, &self.material));
        sections.compliances(a1, w, &self.material).total_m_per_n() + foundation
    }

    /// Hertz compliance (m/N) of the pair of `driver_tooth` and `driven_tooth` at LOA position
    /// `position_m`: the contact line loses the face intervals a fault removes there (the union
    /// over both teeth); `k_h` is proportional to the remaining width.
    #[inline]
    fn hertz_compliance_at(&self, driver_tooth: u32, driven_tooth: u32, position_m: f64) -> f64 {
        if self.faults.is_empty() {
            return self.hertz_compliance_m_per_n;
        }
        let mut gaps = Vec::new();
        for (side, tooth) in [
            (GearSide::Driver, driver_tooth),
            (GearSide::Driven, driven_tooth),
        ] {
            if let Some(damage) = self
                .faulty_tooth(side, tooth)
                .and_then(|f| f.damage.as_ref())
            {
                damage.contact_gaps(self.roll_of_position_m(side, position_m), &mut gaps);
            }
        }
        if gaps.is_empty() {
            return self.hertz_compliance_m_per_n;
        }
        let w = self.geometry.face_width_m;
        let remaining = w - union_length(&mut gaps);
        if remaining <= 0.0 {
            f64::INFINITY
        } else {
            self.hertz_compliance_m_per_n * w / remaining
        }
    }

    /// Whether [`Self::tabulate`] is in effect.
    pub fn is_tabulated(&self) -> bool {
        self.healthy_tables.is_some()
    }

    fn build_table(&self, kinks_m: &[f64], compliance: impl Fn(f64) -> f64) -> ComplianceTable {
        let g = &self.geometry;
        ComplianceTable::build(g.contact_start_m, g.contact_end_m, kinks_m, compliance)
    }

    fn cracked_table(&self, cracked: &CrackedTooth) -> ComplianceTable {
        // The load at LOA position s sits at Tian's alpha = -a1(s); invert a1 for each kink.
        let g = &self.geometry;
        let side = cracked.crack.gear;
        let gear = g.gear(side);
        let kinks_m: Vec<f64> = cracked
            .strips
            .iter()
            .flat_map(|strip| strip.kinks_alpha_rad().iter().copied())
            .map(|alpha| {
                let roll = (-alpha + gear.base_half_angle_rad) * gear.base_radius_m;
                match side {
                    GearSide::Driver => roll,
                    GearSide::Driven => g.line_of_action_m - roll,
                }
            })
            .collect();
        self.build_table(&kinks_m, |s| {
            self.exact_tooth_compliance_m_per_n(side, Some(cracked), s)
        })
    }

    /// Replaces the cracks (the fast path when a crack grows while the simulation runs: only the
    /// cracked teeth's section tables are rebuilt). On error the old cracks stay in effect.
    pub fn set_cracks(&mut self, cracks: &[ToothCrack]) -> Result<(), PhysicsError> {
        let mut built = Vec::with_capacity(cracks.len());
        for (index, crack) in cracks.iter().enumerate() {
            self.check_crack(crack)?;
            if !crack.is_healthy() && self.faulty_tooth(crack.gear, crack.tooth).is_some() {
                return Err(PhysicsError::InvalidCrack(format!(
                    "tooth {} of the {} gear already has a {}; crack another tooth",
                    crack.tooth,
                    crack.gear.as_str(),
                    self.faulty_tooth(crack.gear, crack.tooth)
                        .map_or("fault", |f| f.fault.kind.as_str())
                )));
            }
            if cracks[..index]
                .iter()
                .any(|c| c.gear == crack.gear && c.tooth == crack.tooth)
            {
                return Err(PhysicsError::InvalidCrack(format!(
                    "tooth {} of the {} gear is cracked twice",
                    crack.tooth,
                    crack.gear.as_str()
                )));
            }
            let mut cracked = self.build_cracked_tooth(crack);
            if self.healthy_tables.is_some() {
                cracked.table = Some(self.cracked_table(&cracked));
            }
            built.push(cracked);
        }
        self.reference = cracks
            .first()
            .map_or((GearSide::Driven, 0), |c| (c.gear, c.tooth));
        self.cracks = built;
        Ok(())
    }

    /// Sets the reference tooth (angle 0 of revolution tables) explicitly, e.g. for a healthy
    /// pair whose configured crack has depth 0.
    pub fn set_reference_tooth(&mut self, gear: GearSide, tooth: u32) {
        self.reference = (gear, tooth);
    }

    /// The deepest crack the model accepts at `angle_deg` on `gear` (exclusive; see
    /// [`super::GearGeometry::severed_depth_limit_m`]).
    pub fn severed_depth_limit_m(&self, gear: GearSide, angle_deg: f64) -> f64 {
        self.geometry.gear(gear).severed_depth_limit_m(angle_deg)
    }

    fn check_crack(&self, crack: &ToothCrack) -> Result<(), PhysicsError> {
        let teeth = self.geometry.gear(crack.gear).teeth;
        if crack.tooth >= teeth {
            return Err(PhysicsError::InvalidCrack(format!(
                "crack tooth {} does not exist on the {} gear ({} teeth: 0..{})",
                crack.tooth,
                crack.gear.as_str(),
                teeth,
                teeth - 1
            )));
        }
        if !(crack.angle_deg.is_finite() && crack.angle_deg > 0.0 && crack.angle_deg < 90.0) {
            return Err(PhysicsError::InvalidCrack(format!(
                "crack angle {} deg is outside (0, 90) deg",
                crack.angle_deg
            )));
        }
        if crack.depth_profile_m.is_empty() || crack.depth_profile_m.len() > 64 {
            return Err(PhysicsError::InvalidCrack(format!(
                "the crack depth profile has {} strips; give 1 to 64",
                crack.depth_profile_m.len()
            )));
        }
        let limit = self.severed_depth_limit_m(crack.gear, crack.angle_deg);
        for &depth in &crack.depth_profile_m {
            if !(depth.is_finite() && depth >= 0.0) {
                return Err(PhysicsError::InvalidCrack(format!(
                    "crack depth {depth} m is not a finite non-negative length"
                )));
            }
            if depth >= limit {
                return Err(PhysicsError::CrackTooDeep {
                    depth_m: depth,
                    limit_m: limit,
                    angle_deg: crack.angle_deg,
                });
            }
        }
        Ok(())
    }

    fn build_cracked_tooth(&self, crack: &ToothCrack) -> CrackedTooth {
        let gear = self.geometry.gear(crack.gear);
        let sin_angle = crack.angle_deg.to_radians().sin();
        let root_half = gear.root_half_thickness_m();
        let strips = crack
            .depth_profile_m
            .iter()
            .map(|&depth| {
                let section = (depth > 0.0).then_some(CrackSection {
                    crack_offset_m: root_half - depth * sin_angle,
                    root_half_thickness_m: root_half,
                });
                SectionMoments::new(gear, section, self.quadrature)
            })
            .collect();
        CrackedTooth {
            crack: crack.clone(),
            strips,
            table: None,
        }
    }

    /// The gear pair geometry.
    pub fn geometry(&self) -> &PairGeometry {
        &self.geometry
    }

    /// The cracks in effect.
    pub fn cracks(&self) -> impl Iterator<Item = &ToothCrack> {
        self.cracks.iter().map(|c| &c.crack)
    }

    /// The reference tooth: its pair's entry into contact is angle 0 of revolution tables.
    pub fn reference_tooth(&self) -> (GearSide, u32) {
        self.reference
    }

    /// Pair index whose entry is angle 0 of revolution tables (pair j uses tooth j of both
    /// gears modulo their teeth, so the reference tooth's index is its pair).
    pub fn reference_pair_index(&self) -> i64 {
        i64::from(self.reference.1)
    }

    /// Mesh cycles after which the stiffness repeats: one revolution of the reference gear,
    /// or of both gears' least common multiple when both carry cracks.
    pub fn period_mesh_cycles(&self) -> u64 {
        let teeth = |side| u64::from(self.geometry.gear(side).teeth);
        let mut period = teeth(self.reference.0);
        for crack in &self.cracks {
            period = lcm(period, teeth(crack.crack.gear));
        }
        for fault in &self.faults {
            period = lcm(period, teeth(fault.fault.gear));
        }
        period
    }

    fn cracked_tooth(&self, side: GearSide, tooth: u32) -> Option<&CrackedTooth> {
        self.cracks
            .iter()
            .find(|c| c.crack.gear == side && c.crack.tooth == tooth)
    }

    /// The parts of tooth `tooth` of `side` loaded at LOA position `position_m`.
    pub fn tooth_stiffness(&self, side: GearSide, tooth: u32, position_m: f64) -> ToothStiffness {
        let a1 = self.geometry.load_angle_rad(side, position_m);
        let w = self.geometry.face_width_m;
        let foundation_compliance = self.foundation[side.index()]
            .map_or(0.0, |f| f.compliance_m_per_n(a1, w, &self.material));
        if let Some(faulty) = self.faulty_tooth(side, tooth) {
            let Some(sections) = &faulty.sections else {
                return ToothStiffness {
                    bending_n_per_m: 0.0,
                    shear_n_per_m: 0.0,
                    axial_n_per_m: 0.0,
                    beam_n_per_m: 0.0,
                    foundation_n_per_m: 0.0,
                };
            };
            let b = sections.compliances(a1, w, &self.material);
            return ToothStiffness {
                bending_n_per_m: 1.0 / b.bending_m_per_n,
                shear_n_per_m: 1.0 / b.shear_m_per_n,
                axial_n_per_m: 1.0 / b.axial_m_per_n,
                beam_n_per_m: 1.0 / b.total_m_per_n(),
                foundation_n_per_m: 1.0 / foundation_compliance,
            };
        }
        let beams: Vec<BeamCompliance> = match self.cracked_tooth(side, tooth) {
            Some(cracked) => cracked
                .strips
                .iter()
                .map(|s| s.compliances(a1, w, &self.material))
                .collect(),
            None => vec![self.healthy[side.index()].compliances(a1, w, &self.material)],
        };
        let strips = beams.len() as f64;
        let mean = |f: &dyn Fn(&BeamCompliance) -> f64| beams.iter().map(f).sum::<f64>() / strips;
        ToothStiffness {
            bending_n_per_m: mean(&|b| 1.0 / b.bending_m_per_n),
            shear_n_per_m: mean(&|b| 1.0 / b.shear_m_per_n),
            axial_n_per_m: mean(&|b| 1.0 / b.axial_m_per_n),
            beam_n_per_m: mean(&|b| 1.0 / b.total_m_per_n()),
            foundation_n_per_m: 1.0 / foundation_compliance,
        }
    }

    /// Compliance (m/N) of one tooth at LOA position `s`: beam (strips in parallel) + foundation,
    /// from the tables when tabulated.
    #[inline]
    fn tooth_compliance_m_per_n(&self, side: GearSide, tooth: u32, position_m: f64) -> f64 {
        if let Some(faulty) = self.faulty_tooth(side, tooth) {
            return match &faulty.table {
                Some(table) => table.at(position_m),
                None => self.exact_faulty_compliance_m_per_n(side, faulty, position_m),
            };
        }
        let cracked = self.cracked_tooth(side, tooth);
        if let Some(tables) = &self.healthy_tables {
            return match cracked.and_then(|c| c.table.as_ref()) {
                Some(table) => table.at(position_m),
                None => tables[side.index()].at(position_m),
            };
        }
        self.exact_tooth_compliance_m_per_n(side, cracked, position_m)
    }

    fn exact_tooth_compliance_m_per_n(
        &self,
        side: GearSide,
        cracked: Option<&CrackedTooth>,
        position_m: f64,
    ) -> f64 {
        let a1 = self.geometry.load_angle_rad(side, position_m);
        let w = self.geometry.face_width_m;
        let index = side.index();
        let foundation =
            self.foundation[index].map_or(0.0, |f| f.compliance_m_per_n(a1, w, &self.material));
        let beam = match cracked {
            Some(cracked) if cracked.strips.len() == 1 => cracked.strips[0]
                .compliances(a1, w, &self.material)
                .total_m_per_n(),
            Some(cracked) => {
                let mean_stiffness = cracked
                    .strips
                    .iter()
                    .map(|s| 1.0 / s.compliances(a1, w, &self.material).total_m_per_n())
                    .sum::<f64>()
                    / cracked.strips.len() as f64;
                1.0 / mean_stiffness
            }
            None => self.healthy[index]
                .compliances(a1, w, &self.material)
                .total_m_per_n(),
        };
        beam + foundation
    }

    /// Stiffness (N/m) of pair `pair_index` in contact at LOA position `position_m`.
    #[inline]
    pub fn pair_stiffness_n_per_m(&self, pair_index: i64, position_m: f64) -> f64 {
        let driver_tooth = tooth_of_pair(pair_index, self.geometry.driver.teeth);
        let driven_tooth = tooth_of_pair(pair_index, self.geometry.driven.teeth);
        1.0 / (self.hertz_compliance_at(driver_tooth, driven_tooth, position_m)
            + self.tooth_compliance_m_per_n(GearSide::Driver, driver_tooth, position_m)
            + self.tooth_compliance_m_per_n(GearSide::Driven, driven_tooth, position_m))
    }

    /// Full breakdown of pair `pair_index` at LOA position `position_m`.
    pub fn pair_breakdown(&self, pair_index: i64, position_m: f64) -> PairStiffness {
        let driver_tooth = tooth_of_pair(pair_index, self.geometry.driver.teeth);
        let driven_tooth = tooth_of_pair(pair_index, self.geometry.driven.teeth);
        PairStiffness {
            pair_index,
            driver_tooth,
            driven_tooth,
            position_m,
            stiffness_n_per_m: self.pair_stiffness_n_per_m(pair_index, position_m),
            hertz_n_per_m: 1.0 / self.hertz_compliance_at(driver_tooth, driven_tooth, position_m),
            driver: self.tooth_stiffness(GearSide::Driver, driver_tooth, position_m),
            driven: self.tooth_stiffness(GearSide::Driven, driven_tooth, position_m),
        }
    }

    /// The pairs in contact at driver angle `theta1` (rad, pair 0 enters at 0) and the mesh
    /// stiffness. At the instants where a pair enters or leaves, this is the right-hand limit
    /// (contact is the half-open interval `s_A <= s < s_B`).
    pub fn contact_at(&self, driver_angle_rad: f64) -> MeshContact {
        let g = &self.geometry;
        let cycle = g.mesh_angle_rad();
        let newest = (driver_angle_rad / cycle).floor();
        let phase = driver_angle_rad - newest * cycle;
        let newest = newest as i64;
        let r_b1 = g.driver.base_radius_m;
        let s_new = (g.contact_start_m + r_b1 * phase).max(g.contact_start_m);
        let s_old = s_new + g.base_pitch_m;
        let k_new = self.pair_stiffness_n_per_m(newest, s_new);
        if s_old < g.contact_end_m {
            let k_old = self.pair_stiffness_n_per_m(newest - 1, s_old);
            MeshContact {
                count: 2,
                pair_index: [newest, newest - 1],
                position_m: [s_new, s_old],
                pair_stiffness_n_per_m: [k_new, k_old],
                stiffness_n_per_m: k_new + k_old,
            }
        } else {
            MeshContact {
                count: 1,
                pair_index: [newest, newest - 1],
                position_m: [s_new, s_old],
                pair_stiffness_n_per_m: [k_new, 0.0],
                stiffness_n_per_m: k_new,
            }
        }
    }

    /// Mean mesh stiffness over one period (`period_mesh_cycles`), integrated by Gauss-Legendre
    /// over each smooth piece of each mesh cycle (not sampled), in N/m.
    pub fn mean_stiffness_n_per_m(&self) -> f64 {
        let g = &self.geometry;
        let rule = GaussRule::new(24);
        let double_end = (g.contact_ratio - 1.0) * g.base_pitch_m;
        let cycles = self.period_mesh_cycles();
        let start = self.reference_pair_index();
        let mut sum = 0.0;
        for cycle in 0..cycles as i64 {
            let newest = start + cycle;
            // Over one cycle the newest pair sweeps [s_A, s_A + p_b) and the previous one
            // [s_A + p_b, s_B) during the double-contact part; integrate in s, then divide by p_b.
            let s_a = g.contact_start_m;
            sum += rule.integrate(s_a, s_a + g.base_pitch_m, |s| {
                self.pair_stiffness_n_per_m(newest, s)
            });
            sum += rule.integrate(
                s_a + g.base_pitch_m,
                s_a + g.base_pitch_m + double_end,
                |s| self.pair_stiffness_n_per_m(newest - 1, s),
            );
        }
        sum / (cycles as f64 * g.base_pitch_m)
    }
}

/// Greatest common divisor.
pub(crate) fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// Least common multiple.
pub(crate) fn lcm(a: u64, b: u64) -> u64 {
    a / gcd(a, b) * b
}
