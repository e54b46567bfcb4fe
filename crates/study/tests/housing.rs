//! The housing study (issue 9 item 7) on a small run: depths 0, 1.2 and 2.0 mm, feature
//! windows of 8 revolutions (0.2 s), two windows per depth and a healthy run of three. The
//! claims are computed from the engine's numbers; these tests check that the ones the model
//! supports hold, that each verdict follows from the numbers it reports, and that the
//! thresholds it proposes do what they are proposed for.

use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::DynamicsParams;
use gearbox_sim_study::claims::node_thresholds_on_housing;
use gearbox_sim_study::housing::{HousingStudyParams, IndicatorThresholds};
use gearbox_sim_study::reproduction::{
    Reproduction, ReproductionParams, depth_response, reproduce,
};

fn small_config() -> GearboxConfig {
    let mut config = GearboxConfig::default();
    config.features.window_revolutions = 8;
    config.simulation.settling_time_s = 0.05;
    config
}

fn small_params() -> ReproductionParams {
    ReproductionParams {
        paper_depths_m: vec![0.0, 1.2e-3, 2.0e-3],
        trend_depths_m: vec![0.0],
        duration_s: 0.2,
        stiffness_step_deg: 0.5,
        housing: Some(HousingStudyParams {
            windows: 2,
            healthy_run_s: 0.6,
            // Below the housing's healthy FM4 (2.17) and NA4 (2.31): a healthy gearbox WARNs.
            node_thresholds: Some(IndicatorThresholds {
                fm4_warn: 2.0,
                fm4_error: 4.0,
                na4_warn: 2.1,
                na4_error: 5.0,
            }),
            ..HousingStudyParams::default()
        }),
        ..ReproductionParams::default()
    }
}

fn study() -> &'static Reproduction {
    static STUDY: std::sync::OnceLock<Reproduction> = std::sync::OnceLock::new();
    STUDY.get_or_init(|| reproduce(&small_config(), &small_params()).expect("study runs"))
}

fn claim<'a>(study: &'a Reproduction, id: &str) -> &'a gearbox_sim_study::claims::Claim {
    study
        .claims
        .iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no claim {id}"))
}

#[test]
fn the_seed_claims_hold_on_the_housing_signal() {
    let study = study();
    for id in [
        "housing_sidebands_grow_with_depth",
        "housing_impulse_once_per_revolution",
        "housing_rms_kurtosis_grow_with_depth",
        "housing_fm4_na4_grow_with_depth",
    ] {
        let c = claim(study, id);
        assert!(c.holds, "{id}: {}", c.finding);
    }
    let housing = study.housing.as_ref().expect("housing study");
    assert_eq!(housing.depths.len(), 3);
    assert!(housing.depths.iter().all(|d| d.windows == 2));
    let healthy = housing.healthy.as_ref().expect("healthy run");
    assert_eq!(healthy.windows, 3);
    // The sidebands grow: recomputed from the reported numbers.
    let sums: Vec<f64> = housing
        .depths
        .iter()
        .map(|d| d.housing.sideband_sum)
        .collect();
    assert!(sums.windows(2).all(|w| w[1] > w[0]), "{sums:?}");
    // Healthy, the TSA residual's peak falls where a random angle would; cracked, in the
    // cracked tooth's window in every revolution.
    for d in &housing.depths[1..] {
        assert!(d.impulse.tsa_peak_in_window, "{:?}", d.impulse);
        assert_eq!(d.impulse.revolutions_peak_in_window, d.impulse.revolutions);
    }
    // The housing filters the gear body's response: far smaller RMS.
    for d in &housing.depths {
        assert!(
            d.housing.rms < 0.2 * d.gear_body.rms,
            "{} {}",
            d.housing.rms,
            d.gear_body.rms
        );
    }
}

#[test]
fn the_node_threshold_verdict_follows_from_its_numbers() {
    let study = study();
    let housing = study.housing.as_ref().expect("housing study");
    let c = claim(study, "node_thresholds_on_housing");
    let healthy_fm4 = housing.fm4_proposed.healthy_max;
    let healthy_na4 = housing.na4_proposed.healthy_max;
    // The thresholds given lie below the housing signal's healthy FM4.
    assert!(healthy_fm4 > 2.0, "{healthy_fm4}");
    assert!(!c.holds, "{}", c.finding);
    // Its own proposal: no healthy window WARNs, WARN about 1 mm, ERROR about 2 mm.
    let proposed = IndicatorThresholds {
        fm4_warn: housing.fm4_proposed.warn,
        fm4_error: housing.fm4_proposed.error,
        na4_warn: housing.na4_proposed.warn,
        na4_error: housing.na4_proposed.error,
    };
    assert!(proposed.fm4_warn > healthy_fm4 && proposed.na4_warn > healthy_na4);
    let again = node_thresholds_on_housing(housing, proposed);
    assert!(again.holds, "{}", again.finding);
}

/// The paper's figures run the seed's model whatever the configuration says of the housing:
/// the response is bit-for-bit that of `DynamicsParams::seed_model()`.
#[test]
fn the_paper_figures_run_the_seed_model() {
    let params = ReproductionParams::default();
    let mut housing_on = small_config();
    housing_on.dynamics = DynamicsParams::with_housing();
    let mut seed = small_config();
    seed.dynamics = DynamicsParams::seed_model();
    let a = depth_response(&housing_on, 1.2e-3, 2000, &params).expect("runs");
    let b = depth_response(&seed, 1.2e-3, 2000, &params).expect("runs");
    assert_eq!(a.accel_y_mps2, b.accel_y_mps2);
    assert_eq!(a.displacement_y_m, b.displacement_y_m);
}
