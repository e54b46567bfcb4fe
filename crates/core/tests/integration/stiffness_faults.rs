//! The faults beside the root crack (spall, pitting, chip, missing tooth) in the mesh-stiffness
//! engine: zero severity is exactly healthy, stiffness falls monotonically with severity, the
//! change appears where in the mesh cycle the fault is touched, and its size sits between
//! bounds derived from the section properties (docs/design/faults.md).
//!
//! Literature for the sign and the place: Chaari, Baccar, Abbes, Haddar 2008 (Eur. J. Mech.
//! A/Solids 27:691, spalling and tooth breakage: the mesh stiffness falls while the faulty
//! tooth is in contact, a spall's Hertz loss only while the contact is on it, a breakage's only
//! near the tip); the contact ratio argument for a missing tooth (faults.md, "Chipping / tooth
//! breakage": with eps = 1.63 no pair is in contact for 2 - eps = 0.37 mesh periods).

use gearbox_sim_core::physics::{
    Chip, FaultKind, GearPairParams, GearSide, MaterialParams, MeshStiffness, PhysicsError,
    Pitting, Quadrature, Spall, ToothCrack, ToothFault,
};

fn engine(faults: &[ToothFault]) -> MeshStiffness {
    let mut e = MeshStiffness::new(
        &GearPairParams::default(),
        &MaterialParams::default(),
        &[ToothCrack::uniform(GearSide::Driven, 0, 0.0, 60.0)],
        Quadrature::default(),
    )
    .unwrap();
    e.set_faults(faults).unwrap();
    e
}

fn spall(depth_m: f64, width_m: f64) -> ToothFault {
    ToothFault {
        gear: GearSide::Driven,
        tooth: 0,
        kind: FaultKind::Spall(Spall {
            center_offset_m: 0.0,
            length_m: 1.0e-3,
            width_m,
            face_offset_m: 0.0,
            depth_m,
        }),
    }
}

fn pitting(count: u32, depth_m: f64, max_radius_m: f64) -> ToothFault {
    ToothFault {
        gear: GearSide::Driven,
        tooth: 0,
        kind: FaultKind::Pitting(Pitting {
            count,
            min_radius_m: 0.2e-3,
            max_radius_m,
            depth_m,
            region_offset_m: (-1.0e-3, 1.0e-3),
            seed: 7,
        }),
    }
}

fn chip(length_m: f64, width_m: f64) -> ToothFault {
    ToothFault {
        gear: GearSide::Driven,
        tooth: 0,
        kind: FaultKind::Chip(Chip { length_m, width_m }),
    }
}

fn missing(gear: GearSide, tooth: u32) -> ToothFault {
    ToothFault {
        gear,
        tooth,
        kind: FaultKind::Missing,
    }
}

/// Positions on the path of contact of pair 0 (driven tooth 0, driver tooth 0).
fn positions(e: &MeshStiffness, n: usize) -> Vec<f64> {
    let g = e.geometry();
    (0..n)
        .map(|i| {
            g.contact_start_m + (g.contact_end_m - g.contact_start_m) * (i as f64 + 0.5) / n as f64
        })
        .collect()
}

/// Roll distance on the driven tooth at LOA position `s`, and its flank radius.
fn driven_radius_m(e: &MeshStiffness, s: f64) -> f64 {
    let g = e.geometry();
    let roll = g.line_of_action_m - s;
    (g.driven.base_radius_m.powi(2) + roll * roll).sqrt()
}

#[test]
fn zero_severity_is_exactly_healthy() {
    let healthy = engine(&[]);
    let zero = [spall(0.0, 5e-3), pitting(0, 1e-4, 0.5e-3), chip(0.0, 5e-3)];
    for fault in zero {
        let mut a = engine(std::slice::from_ref(&fault));
        let mut b = healthy.clone();
        for s in positions(&healthy, 101) {
            assert_eq!(
                a.pair_stiffness_n_per_m(0, s),
                b.pair_stiffness_n_per_m(0, s)
            );
        }
        a.tabulate();
        b.tabulate();
        for s in positions(&healthy, 101) {
            assert_eq!(
                a.pair_stiffness_n_per_m(0, s),
                b.pair_stiffness_n_per_m(0, s)
            );
        }
        assert_eq!(a.mean_stiffness_n_per_m(), b.mean_stiffness_n_per_m());
        assert_eq!(a.faults().count(), 0);
    }
}

/// Stiffness never rises with severity, at any contact position, for every fault.
#[test]
fn stiffness_falls_monotonically_with_severity() {
    let series: Vec<Vec<ToothFault>> = vec![
        [0.0, 0.05e-3, 0.1e-3, 0.2e-3, 0.4e-3]
            .map(|d| spall(d, 5e-3))
            .to_vec(),
        [1e-3, 4e-3, 8e-3, 16e-3].map(|w| spall(0.2e-3, w)).to_vec(),
        [0, 5, 20, 60].map(|n| pitting(n, 0.1e-3, 0.5e-3)).to_vec(),
        [0.3e-3, 0.4e-3, 0.6e-3]
            .map(|r| pitting(30, 0.1e-3, r))
            .to_vec(),
        [0.0, 0.5e-3, 1.0e-3, 2.0e-3]
            .map(|b| chip(b, 10e-3))
            .to_vec(),
        [2e-3, 8e-3, 14e-3, 20e-3].map(|c| chip(1.5e-3, c)).to_vec(),
    ];
    for faults in series {
        let engines: Vec<_> = faults
            .iter()
            .map(|f| engine(std::slice::from_ref(f)))
            .collect();
        for s in positions(&engines[0], 300) {
            for pair in engines.windows(2) {
                let (a, b) = (
                    pair[0].pair_stiffness_n_per_m(0, s),
                    pair[1].pair_stiffness_n_per_m(0, s),
                );
                assert!(b <= a * (1.0 + 1e-12), "{:?}: {b} > {a} at s = {s}", faults);
            }
        }
        let means: Vec<f64> = engines.iter().map(|e| e.mean_stiffness_n_per_m()).collect();
        assert!(
            means.windows(2).all(|m| m[1] < m[0] + 1e-9 * m[0]),
            "{means:?}"
        );
    }
}

/// A spall changes the stiffness only where the contact is on it or above it (closer to the
/// tip: the sections under the spall then carry the bending moment); its size lies between the
/// Hertz-only loss (contact width W - l) and the loss of a tooth narrowed by l over its whole
/// height (the strip removed through the thickness).
#[test]
fn spall_acts_on_and_above_it_within_section_bounds() {
    let (w, l) = (20e-3, 10e-3);
    let healthy = engine(&[]);
    let spalled = engine(&[spall(0.2e-3, l)]);
    let g = healthy.geometry();
    let pitch = g.driven.pitch_radius_m;
    // Spall centre at the pitch circle, 1 mm long along the profile.
    let r_b = g.driven.base_radius_m;
    let centre = (pitch * pitch - r_b * r_b) / (2.0 * r_b);
    let radius_at = |s: f64| (r_b * r_b + 2.0 * r_b * s).sqrt();
    let (inner, outer) = (radius_at(centre - 0.5e-3), radius_at(centre + 0.5e-3));
    let hertz_share = |s: f64| {
        let b = healthy.pair_breakdown(0, s);
        b.stiffness_n_per_m / b.hertz_n_per_m
    };
    let mut on_spall = 0;
    for s in positions(&healthy, 400) {
        let r = driven_radius_m(&healthy, s);
        let k0 = healthy.pair_stiffness_n_per_m(0, s);
        let k = spalled.pair_stiffness_n_per_m(0, s);
        let loss = 1.0 - k / k0;
        if r < inner - 1e-7 {
            assert!(
                loss.abs() < 1e-10,
                "below the spall: loss {loss} at r = {r}"
            );
        } else if r < outer {
            on_spall += 1;
            // Hertz alone: 1/k = 1/k0 + c_h (W / (W - l) - 1).
            let hertz_only = 1.0 - 1.0 / (1.0 + hertz_share(s) * (w / (w - l) - 1.0));
            assert!(
                loss > hertz_only * 0.999,
                "on the spall: {loss} < {hertz_only}"
            );
            // Upper bound: the whole pair (but the other tooth) narrowed to W - l.
            assert!(loss < l / w, "on the spall: {loss}");
        } else {
            assert!(
                loss > 0.0 && loss < 0.2,
                "above the spall: loss {loss} at r = {r}"
            );
        }
    }
    assert!(on_spall > 10);
}

/// Pits: deterministic from the seed, more pits keep the old ones (same field, monotone), and
/// no change where the contact is below the pitted band.
#[test]
fn pitting_is_seeded_and_local() {
    let a = engine(&[pitting(40, 0.1e-3, 0.5e-3)]);
    let b = engine(&[pitting(40, 0.1e-3, 0.5e-3)]);
    let healthy = engine(&[]);
    let g = healthy.geometry();
    let band_inner = g.driven.pitch_radius_m - 1.0e-3;
    let mut changed = 0;
    for s in positions(&healthy, 300) {
        assert_eq!(
            a.pair_stiffness_n_per_m(0, s),
            b.pair_stiffness_n_per_m(0, s)
        );
        let loss = 1.0 - a.pair_stiffness_n_per_m(0, s) / healthy.pair_stiffness_n_per_m(0, s);
        // Pit centres lie in the band; a pit reaches at most its radius (arc length) below it.
        if driven_radius_m(&healthy, s) < band_inner - 0.6e-3 {
            assert!(loss.abs() < 1e-10, "{loss}");
        } else if loss > 1e-6 {
            changed += 1;
        }
        assert!(loss < 0.3);
    }
    assert!(changed > 20, "{changed}");
    let other_seed = {
        let mut f = pitting(40, 0.1e-3, 0.5e-3);
        if let FaultKind::Pitting(p) = &mut f.kind {
            p.seed = 8;
        }
        engine(&[f])
    };
    assert_ne!(
        other_seed.mean_stiffness_n_per_m(),
        a.mean_stiffness_n_per_m()
    );
}

/// A chip acts only while the contact is above its start radius (the sections below the load
/// are intact), and a chip through the whole face leaves the tip with no contact width.
#[test]
fn chip_acts_only_near_the_tip() {
    let healthy = engine(&[]);
    let chipped = engine(&[chip(1.0e-3, 20e-3)]);
    let start = healthy.geometry().driven.tip_radius_m - 1.0e-3;
    let mut near_tip = Vec::new();
    for s in positions(&healthy, 400) {
        let loss =
            1.0 - chipped.pair_stiffness_n_per_m(0, s) / healthy.pair_stiffness_n_per_m(0, s);
        if driven_radius_m(&healthy, s) < start - 1e-7 {
            assert!(loss.abs() < 1e-10, "{loss}");
        } else {
            near_tip.push(loss);
        }
    }
    assert!(!near_tip.is_empty());
    // The width left at the contact falls towards the tip: so does the stiffness.
    assert!(near_tip.iter().all(|&l| l > 0.0));
    assert!(near_tip.iter().copied().fold(0.0, f64::max) > 0.3);
}

/// A missing tooth: its pair carries nothing; the mesh stiffness is zero for 2 - eps mesh
/// periods per revolution of its gear and unchanged where the tooth is not in contact.
#[test]
fn missing_tooth_leaves_a_gap_of_two_minus_eps_mesh_periods() {
    let healthy = engine(&[]);
    let e = engine(&[missing(GearSide::Driven, 0)]);
    let g = e.geometry();
    let eps = g.contact_ratio;
    assert!((eps - 1.63).abs() < 0.01, "{eps}");
    for s in positions(&e, 50) {
        assert_eq!(e.pair_stiffness_n_per_m(0, s), 0.0);
        assert_eq!(
            e.pair_stiffness_n_per_m(1, s),
            healthy.pair_stiffness_n_per_m(1, s)
        );
    }
    let cycle = g.mesh_angle_rad();
    let samples = 25 * 2000;
    let zero = (0..samples)
        .filter(|&i| {
            let theta = (i as f64 + 0.5) / samples as f64 * 25.0 * cycle;
            e.contact_at(theta).stiffness_n_per_m == 0.0
        })
        .count();
    let fraction_of_cycle = zero as f64 / 2000.0;
    assert!(
        (fraction_of_cycle - (2.0 - eps)).abs() < 2e-3,
        "{fraction_of_cycle} vs {}",
        2.0 - eps
    );
    // The mean over the revolution drops by about one pair's share of one mesh cycle's
    // load-carrying: between (2 - eps) and eps of one cycle's mean out of 25.
    let drop = 1.0 - e.mean_stiffness_n_per_m() / healthy.mean_stiffness_n_per_m();
    assert!(drop > (2.0 - eps) / 25.0 && drop < eps / 25.0, "{drop}");
}

/// Several faults at once on different teeth (and a crack) act independently: each pair sees
/// only its own teeth's faults.
#[test]
fn several_faults_act_independently() {
    let faults = vec![
        spall(0.2e-3, 8e-3),
        ToothFault {
            tooth: 5,
            ..pitting(30, 0.1e-3, 0.5e-3)
        },
        ToothFault {
            gear: GearSide::Driver,
            tooth: 12,
            ..chip(1.0e-3, 10e-3)
        },
        missing(GearSide::Driver, 20),
    ];
    let mut all = engine(&faults);
    all.set_cracks(&[ToothCrack::uniform(GearSide::Driven, 9, 1.0e-3, 60.0)])
        .unwrap();
    let mut crack_only = engine(&[]);
    crack_only
        .set_cracks(&[ToothCrack::uniform(GearSide::Driven, 9, 1.0e-3, 60.0)])
        .unwrap();
    let single: Vec<MeshStiffness> = faults
        .iter()
        .map(|f| engine(std::slice::from_ref(f)))
        .collect();
    // Pair j uses driver tooth j mod 30 and driven tooth j mod 25.
    let cases: [(i64, &MeshStiffness); 5] = [
        (0, &single[0]),  // driven 0, driver 0
        (5, &single[1]),  // driven 5
        (12, &single[2]), // driver 12, driven 12
        (20, &single[3]), // driver 20, driven 20
        (9, &crack_only), // driven 9
    ];
    for (pair, reference) in cases {
        for s in positions(&all, 60) {
            let (a, b) = (
                all.pair_stiffness_n_per_m(pair, s),
                reference.pair_stiffness_n_per_m(pair, s),
            );
            assert!(
                (a - b).abs() <= 1e-12 * b.max(1.0),
                "pair {pair}: {a} vs {b}"
            );
        }
    }
    assert_eq!(all.period_mesh_cycles(), 150);
}

/// The tabulated engine (the dynamics') matches the exact quadrature with faults too.
#[test]
fn tabulated_faults_match_exact() {
    let faults = vec![
        spall(0.2e-3, 8e-3),
        ToothFault {
            tooth: 5,
            ..pitting(30, 0.1e-3, 0.5e-3)
        },
        ToothFault {
            tooth: 12,
            ..chip(1.0e-3, 10e-3)
        },
    ];
    let exact = engine(&faults);
    let mut tabulated = exact.clone();
    tabulated.tabulate();
    let mut worst: f64 = 0.0;
    for pair in [0, 5, 12] {
        for s in positions(&exact, 997) {
            let (a, b) = (
                exact.pair_stiffness_n_per_m(pair, s),
                tabulated.pair_stiffness_n_per_m(pair, s),
            );
            worst = worst.max((a / b - 1.0).abs());
        }
    }
    assert!(worst < 1e-6, "worst relative error {worst}");
}

#[test]
fn bad_faults_are_named() {
    let mut e = engine(&[]);
    let too_deep = spall(5e-3, 5e-3);
    let err = e.set_faults(&[too_deep]).unwrap_err();
    assert!(
        matches!(&err, PhysicsError::InvalidFault(m) if m.contains("depth")),
        "{err}"
    );
    let off_face = spall(0.1e-3, 30e-3);
    assert!(e.set_faults(&[off_face]).is_err());
    let no_tooth = ToothFault {
        tooth: 25,
        ..chip(1e-3, 1e-3)
    };
    let err = e.set_faults(&[no_tooth]).unwrap_err();
    assert!(err.to_string().contains("does not exist"), "{err}");
    let twice = [spall(0.1e-3, 5e-3), chip(1e-3, 5e-3)];
    assert!(
        e.set_faults(&twice)
            .unwrap_err()
            .to_string()
            .contains("two faults")
    );
    // A fault on a cracked tooth, and a crack on a faulty tooth, are refused.
    e.set_cracks(&[ToothCrack::uniform(GearSide::Driven, 0, 1e-3, 60.0)])
        .unwrap();
    assert!(e.set_faults(&[spall(0.1e-3, 5e-3)]).is_err());
    e.set_cracks(&[]).unwrap();
    e.set_faults(&[spall(0.1e-3, 5e-3)]).unwrap();
    assert!(
        e.set_cracks(&[ToothCrack::uniform(GearSide::Driven, 0, 1e-3, 60.0)])
            .is_err()
    );
    // On error the old faults stay.
    assert!(e.set_faults(&[chip(10e-3, 1e-3)]).is_err());
    assert_eq!(e.faults().count(), 1);
}

/// Where in the mesh cycle each fault on driven tooth 0 changes the mesh stiffness, over one
/// revolution of the driven gear (contact_at, both pairs): only while tooth 0's pair is in
/// contact (driver angle [0, eps) mesh cycles from its entry), from its entry at the driven tip
/// down to where the contact passes below the fault's lowest point on the flank (the sections
/// between the load and the root carry the damage: Chaari et al. 2008), and in the single or
/// double contact region that position predicts: a tip chip while two pairs share the load
/// (approach, [0, eps - 1)), a spall at the pitch circle with its largest loss in single contact
/// (the pitch point lies in [eps - 1, 1)), a missing tooth with no stiffness over pair 0's single
/// contact.
#[test]
fn faults_act_where_in_the_mesh_cycle_their_position_predicts() {
    let healthy = engine(&[]);
    let g = healthy.geometry().clone();
    let cycle = g.mesh_angle_rad();
    let eps = g.contact_ratio;
    let r_b2 = g.driven.base_radius_m;
    // Driver angle since pair 0's entry at which the contact is at driven flank radius r.
    let phase_at_radius = |r: f64| {
        let s = g.line_of_action_m - (r * r - r_b2 * r_b2).sqrt();
        (s - g.contact_start_m) / g.driver.base_radius_m
    };
    let arc_radius = |s: f64| (r_b2 * r_b2 + 2.0 * r_b2 * s).sqrt();
    let pitch_arc = (g.driven.pitch_radius_m.powi(2) - r_b2 * r_b2) / (2.0 * r_b2);
    let spall_inner = arc_radius(pitch_arc - 0.5e-3);
    let chip_start = g.driven.tip_radius_m - 1.0e-3;
    let cases: Vec<(&str, ToothFault, f64)> = vec![
        ("spall", spall(0.2e-3, 10e-3), phase_at_radius(spall_inner)),
        ("chip", chip(1.0e-3, 20e-3), phase_at_radius(chip_start)),
        ("missing", missing(GearSide::Driven, 0), eps * cycle),
    ];
    let steps = 25 * 400;
    let step = 25.0 * cycle / steps as f64;
    for (name, fault, predicted_end) in cases {
        let faulty = engine(&[fault]);
        let mut changed = Vec::new();
        for i in 0..steps {
            let theta = (i as f64 + 0.5) * step;
            let (a, b) = (faulty.contact_at(theta), healthy.contact_at(theta));
            let pair0 = (0..a.count).any(|p| a.pair_index[p].rem_euclid(25) == 0);
            let loss = 1.0 - a.stiffness_n_per_m / b.stiffness_n_per_m;
            if !pair0 {
                assert_eq!(
                    a.stiffness_n_per_m, b.stiffness_n_per_m,
                    "{name} at {theta}"
                );
            } else if loss.abs() > 1e-10 {
                changed.push((theta, loss, a.count));
            }
        }
        let first = changed.first().expect("a change").0;
        let last = changed.last().expect("a change").0;
        eprintln!(
            "{name}: changes over [{:.3}, {:.3}] mesh cycles after pair 0's entry, predicted [0, {:.3}]",
            first / cycle,
            last / cycle,
            predicted_end / cycle
        );
        assert!(first < step, "{name} starts at {first}");
        assert!(
            (last - predicted_end).abs() < 2.0 * step,
            "{name} ends at {last}"
        );
        match name {
            "chip" => {
                assert!(predicted_end < (eps - 1.0) * cycle);
                assert!(
                    changed.iter().all(|c| c.2 == 2),
                    "chip outside double contact"
                );
            }
            "spall" => {
                let pitch = g.pitch_point_phase();
                assert!(
                    pitch > eps - 1.0 && pitch < 1.0,
                    "pitch point phase {pitch}"
                );
                let worst = changed.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
                assert_eq!(
                    worst.2, 1,
                    "the spall's largest loss is not in single contact"
                );
            }
            _ => {
                // No pair carries load over pair 0's single contact, [eps - 1, 1) cycles.
                for c in &changed {
                    let single = c.0 > (eps - 1.0) * cycle && c.0 < cycle;
                    assert_eq!(c.1 == 1.0, single, "missing tooth at {}", c.0 / cycle);
                }
            }
        }
    }
}
