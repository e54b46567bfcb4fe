//! The seed paper's claims, checked against the study's numbers: one function per claim, each
//! returning its [`Claim`] (the criterion applied, whether it holds, the numbers behind it).

use serde::Serialize;
use serde_json::json;

use super::housing::{HousingDepth, HousingStudy, IndicatorThresholds};
use super::reproduction::{DepthResponse, PolynomialFit, Reproduction, SignalIndicators};
use gearbox_sim_core::signal::stats::rms;

/// One checked claim of the paper.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short identifier.
    pub id: &'static str,
    /// What the paper says (paraphrased, with the figure).
    pub paper: &'static str,
    /// The criterion applied to our numbers.
    pub criterion: String,
    /// Whether our model satisfies the criterion.
    pub holds: bool,
    /// What our model gives, in words with the numbers.
    pub finding: String,
    /// The numbers behind the finding.
    pub evidence: serde_json::Value,
}

/// Threshold below which a change of a mesh-harmonic amplitude counts as "barely changed".
pub const HARMONIC_CHANGE_LIMIT: f64 = 0.10;
/// R^2 a straight line must reach for RMS(q) to count as linear.
pub const LINEAR_R2_LIMIT: f64 = 0.99;

/// Every claim, in the order they are reported.
pub fn check_claims(study: &Reproduction) -> Vec<Claim> {
    let mut claims = vec![
        stiffness_falls_with_depth(study),
        largest_loss_at_cracked_tooth_entry(study),
        impulses_once_per_cracked_gear_revolution(study),
        first_mesh_harmonics_barely_change(study),
        sidebands_appear_and_grow(study),
        rms_linear_in_depth(study),
        kurtosis_sudden_at_severe_cracks(study),
        rms_and_kurtosis_grow_with_depth(study),
    ];
    if let Some(housing) = &study.housing {
        claims.extend(check_housing_claims(study, housing));
    }
    claims
}

/// The housing study's claims (issue 9 item 7): the seed's claims re-checked on the housing
/// sensor's signal, and the node's thresholds on it when the study was given them.
pub fn check_housing_claims(study: &Reproduction, housing: &HousingStudy) -> Vec<Claim> {
    let mut claims = vec![
        housing_sidebands_grow_with_depth(study, housing),
        housing_impulse_once_per_revolution(study, housing),
        housing_rms_kurtosis_grow_with_depth(housing),
        housing_fm4_na4_grow_with_depth(housing),
    ];
    if let Some(t) = housing.params.node_thresholds {
        claims.push(node_thresholds_on_housing(housing, t));
    }
    claims
}

/// Indices of the housing depths that are paper depths.
fn housing_paper(study: &Reproduction, housing: &HousingStudy) -> Vec<usize> {
    (0..housing.depths.len())
        .filter(|&i| study.is_paper_depth(housing.depths[i].depth_m))
        .collect()
}

/// Whether `values` restricted to `indices` strictly increase.
fn increasing_at(values: &[f64], indices: &[usize]) -> bool {
    let picked: Vec<f64> = indices.iter().map(|&i| values[i]).collect();
    strictly_increasing(&picked)
}

/// Shallowest depth (mm) from which `values` strictly increase to the deepest one.
fn increasing_from_mm(depths_mm: &[f64], values: &[f64]) -> f64 {
    let last_drop = values.windows(2).rposition(|w| w[1] <= w[0]);
    last_drop.map_or(depths_mm[0], |i| depths_mm[i + 1])
}

/// Fig. 13 on the housing: sidebands at f_mesh +- k f_shaft grow with depth.
pub fn housing_sidebands_grow_with_depth(study: &Reproduction, housing: &HousingStudy) -> Claim {
    let paper = housing_paper(study, housing);
    let depths_mm: Vec<f64> = housing.depths.iter().map(|d| d.depth_m * 1e3).collect();
    let sum: Vec<f64> = housing
        .depths
        .iter()
        .map(|d| d.housing.sideband_sum)
        .collect();
    let rel: Vec<f64> = housing
        .depths
        .iter()
        .map(|d| d.housing.sideband_sum / d.housing.harmonics[0])
        .collect();
    let healthy = housing.index_of(0.0);
    let spectrum = housing.index_of(study.params.spectrum_depth_m);
    let grows = increasing_at(&sum, &paper);
    let above_noise = sum[spectrum] > 2.0 * sum[healthy];
    Claim {
        id: "housing_sidebands_grow_with_depth",
        paper: "Fig. 13, on the housing sensor (issue 9): sidebands at f_mesh +- k x f_shaft grow with depth",
        criterion: format!(
            "on the housing sensor's y (noise included), the sum of the sidebands n f_mesh +- k f_shaft (n = 1..{}, k = 1..{}) strictly increases over the paper's depths, and at {} mm it is more than twice the healthy sum (noise and the residual of the healthy run)",
            study.params.harmonics,
            study.params.sideband_orders,
            housing.depths[spectrum].depth_m * 1e3
        ),
        holds: grows && above_noise && paper.len() >= 2,
        finding: format!(
            "sideband sum / fundamental on the housing: healthy {:.2e}, at {} mm {:.3e}, at {} mm {:.3e}; strictly increasing over the paper's depths: {grows}, over every depth: {} (from {} mm on)",
            rel[healthy],
            depths_mm[spectrum],
            rel[spectrum],
            depths_mm[depths_mm.len() - 1],
            rel[rel.len() - 1],
            strictly_increasing(&sum),
            increasing_from_mm(&depths_mm, &sum)
        ),
        evidence: json!({
            "depth_mm": depths_mm,
            "housing_sideband_sum_mps2": sum,
            "housing_sideband_over_fundamental": rel,
            "gear_body_sideband_sum_mps2": housing.depths.iter().map(|d| d.gear_body.sideband_sum).collect::<Vec<_>>(),
        }),
    }
}

/// Fig. 10 on the housing: one impulse per revolution of the cracked gear, where its cracked
/// tooth meshes.
pub fn housing_impulse_once_per_revolution(study: &Reproduction, housing: &HousingStudy) -> Claim {
    let paper = housing_paper(study, housing);
    let checked: Vec<usize> = paper
        .iter()
        .copied()
        .filter(|&i| housing.depths[i].depth_m >= study.params.spectrum_depth_m - 1e-9)
        .collect();
    let share = |i: usize| {
        let m = &housing.depths[i].impulse;
        m.revolutions_peak_in_window as f64 / m.revolutions.max(1) as f64
    };
    let holds = !checked.is_empty()
        && checked
            .iter()
            .all(|&i| housing.depths[i].impulse.tsa_peak_in_window && share(i) >= 0.9);
    let rows: Vec<serde_json::Value> = housing
        .depths
        .iter()
        .enumerate()
        .map(|(i, d)| {
            json!({
                "depth_mm": d.depth_m * 1e3,
                "measure": d.impulse,
                "share_of_revolutions_peak_in_window": share(i),
            })
        })
        .collect();
    let shallowest = housing
        .depths
        .iter()
        .enumerate()
        .rev()
        .take_while(|(i, d)| d.impulse.tsa_peak_in_window && share(*i) >= 0.9)
        .last()
        .map(|(_, d)| d.depth_m * 1e3);
    let window = housing.depths[0].impulse.window_fraction;
    Claim {
        id: "housing_impulse_once_per_revolution",
        paper: "Fig. 10, on the housing sensor (issue 9): one impulse per revolution of the cracked gear",
        criterion: format!(
            "for every paper depth from {} mm on, the largest |residual| of the housing signal's TSA over the cracked gear's revolution lies in the cracked tooth's meshing window (half a mesh period before its pair's entry to one after its exit, {:.1} % of a revolution), and so does the largest |residual| of at least 90 % of the single revolutions",
            study.params.spectrum_depth_m * 1e3,
            100.0 * window
        ),
        holds,
        finding: format!(
            "share of revolutions whose peak is in the window: {}; TSA peak in the window from {} mm on (every deeper depth too); a random angle would hit {:.1} %",
            housing
                .depths
                .iter()
                .enumerate()
                .filter(|(_, d)| study.is_paper_depth(d.depth_m))
                .map(|(i, d)| format!("{:.0} % at {} mm", 100.0 * share(i), d.depth_m * 1e3))
                .collect::<Vec<_>>()
                .join(", "),
            shallowest.map_or("no depth".into(), |d| format!("{d}")),
            100.0 * window
        ),
        evidence: json!(rows),
    }
}

/// Trend of each indicator over the housing depths, in words and numbers.
fn trend_evidence(
    depths_mm: &[f64],
    name: &str,
    values: &[f64],
    paper: &[usize],
) -> serde_json::Value {
    let healthy = values[0];
    json!({
        "indicator": name,
        "values": values,
        "strictly_increasing_over_paper_depths": increasing_at(values, paper),
        "strictly_increasing_over_every_depth": strictly_increasing(values),
        "strictly_increasing_from_mm": increasing_from_mm(depths_mm, values),
        "first_departure_5pct_mm": departure_depth(depths_mm, values, 0.05),
        "change_at_deepest_pct": 100.0 * (values[values.len() - 1] / healthy - 1.0),
    })
}

/// A named indicator of a housing depth.
type HousingIndicator<'a> = (&'a str, fn(&HousingDepth) -> f64);

fn housing_trend_claim(
    housing: &HousingStudy,
    id: &'static str,
    paper_text: &'static str,
    picks: [HousingIndicator; 2],
) -> Claim {
    let depths_mm: Vec<f64> = housing.depths.iter().map(|d| d.depth_m * 1e3).collect();
    let paper: Vec<usize> = (0..depths_mm.len())
        .filter(|&i| {
            crate::reproduction::PAPER_DEPTHS_MM
                .iter()
                .any(|p| (p - depths_mm[i]).abs() < 1e-6)
        })
        .collect();
    let mut holds = paper.len() >= 2;
    let mut words = Vec::new();
    let mut evidence = Vec::new();
    for (name, pick) in picks {
        let values: Vec<f64> = housing.depths.iter().map(pick).collect();
        let over_paper = increasing_at(&values, &paper);
        holds &= over_paper;
        words.push(format!(
            "{name} {:.4} healthy -> {:.4} at {} mm ({:+.1} %), strictly increasing over the paper's depths: {over_paper}, over every depth: {} (from {} mm on)",
            values[0],
            values[values.len() - 1],
            depths_mm[depths_mm.len() - 1],
            100.0 * (values[values.len() - 1] / values[0] - 1.0),
            strictly_increasing(&values),
            increasing_from_mm(&depths_mm, &values)
        ));
        evidence.push(trend_evidence(&depths_mm, name, &values, &paper));
    }
    Claim {
        id,
        paper: paper_text,
        criterion: "on the housing sensor's y (mean over the feature windows of each depth), each indicator strictly increases over the paper's depths 0, 0.4, ..., 2.0 mm (the finer grid reported beside)".into(),
        holds,
        finding: words.join("; "),
        evidence: json!({ "depth_mm": depths_mm, "trends": evidence }),
    }
}

/// Sec. 4 on the housing: RMS and kurtosis increase with depth.
pub fn housing_rms_kurtosis_grow_with_depth(housing: &HousingStudy) -> Claim {
    housing_trend_claim(
        housing,
        "housing_rms_kurtosis_grow_with_depth",
        "Sec. 4, on the housing sensor (issue 9): RMS and kurtosis increase as the crack grows",
        [
            ("RMS [m/s^2]", |d| d.rms.mean),
            ("kurtosis", |d| d.kurtosis.mean),
        ],
    )
}

/// The node's indicators on the housing: FM4 and NA4 increase with depth.
pub fn housing_fm4_na4_grow_with_depth(housing: &HousingStudy) -> Claim {
    housing_trend_claim(
        housing,
        "housing_fm4_na4_grow_with_depth",
        "not in the paper: the node's condition indicators FM4 and NA4 (issue 9) increase as the crack grows on the housing sensor",
        [("FM4", |d| d.fm4.mean), ("NA4", |d| d.na4.mean)],
    )
}

/// The node's thresholds, derived on the gear body, applied to the housing signal: healthy
/// windows never WARN, the mean reaches WARN by about 1 mm and ERROR by about 2 mm.
pub fn node_thresholds_on_housing(housing: &HousingStudy, t: IndicatorThresholds) -> Claim {
    let p = &housing.params;
    let depths_mm: Vec<f64> = housing.depths.iter().map(|d| d.depth_m * 1e3).collect();
    let fm4: Vec<f64> = housing.depths.iter().map(|d| d.fm4.mean).collect();
    let na4: Vec<f64> = housing.depths.iter().map(|d| d.na4.mean).collect();
    let healthy_fm4 = housing.fm4_proposed.healthy_max;
    let healthy_na4 = housing.na4_proposed.healthy_max;
    let healthy_ok = healthy_fm4 < t.fm4_warn && healthy_na4 < t.na4_warn;
    // WARN when either indicator reaches its WARN value, as the node does.
    let level_from = |fm4_level: f64, na4_level: f64| {
        let a = crate::housing::reaches_from_mm(&depths_mm, &fm4, fm4_level);
        let b = crate::housing::reaches_from_mm(&depths_mm, &na4, na4_level);
        match (a, b) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        }
    };
    let warn_from = level_from(t.fm4_warn, t.na4_warn);
    let error_from = level_from(t.fm4_error, t.na4_error);
    let (warn_mm, error_mm) = (p.warn_depth_m * 1e3, p.error_depth_m * 1e3);
    // "About": within 0.5 mm of the intended depth.
    let near = |v: Option<f64>, want: f64| v.is_some_and(|d| (d - want).abs() <= 0.5);
    Claim {
        id: "node_thresholds_on_housing",
        paper: "not in the paper: the node's default thresholds (derived on the gear body) on the housing sensor (issue 9)",
        criterion: format!(
            "with FM4 WARN {} / ERROR {} and NA4 WARN {} / ERROR {}: no healthy window reaches WARN, the mean of the windows reaches WARN within 0.5 mm of {warn_mm} mm and ERROR within 0.5 mm of {error_mm} mm",
            t.fm4_warn, t.fm4_error, t.na4_warn, t.na4_error
        ),
        holds: healthy_ok && near(warn_from, warn_mm) && near(error_from, error_mm),
        finding: format!(
            "largest healthy window FM4 {healthy_fm4:.3}, NA4 {healthy_na4:.3}; WARN from {} mm, ERROR from {} mm; proposed for the housing: FM4 WARN {:.3} / ERROR {:.3}, NA4 WARN {:.3} / ERROR {:.3}",
            warn_from.map_or("no depth".into(), |d| format!("{d:.2}")),
            error_from.map_or("no depth".into(), |d| format!("{d:.2}")),
            housing.fm4_proposed.warn,
            housing.fm4_proposed.error,
            housing.na4_proposed.warn,
            housing.na4_proposed.error
        ),
        evidence: json!({
            "node_thresholds": t,
            "healthy_run": housing.healthy,
            "depth_mm": depths_mm,
            "fm4_mean": fm4,
            "na4_mean": na4,
            "fm4_proposed": housing.fm4_proposed,
            "na4_proposed": housing.na4_proposed,
        }),
    }
}

/// The simulated depths in mm and the indices of the healthy and the deepest one.
struct DepthAxis {
    depths_mm: Vec<f64>,
    healthy: usize,
    deepest: usize,
}

impl DepthAxis {
    fn of(study: &Reproduction) -> Self {
        let depths_mm: Vec<f64> = study.depths_m().iter().map(|d| d * 1e3).collect();
        Self {
            deepest: depths_mm.len() - 1,
            healthy: study.index_of(0.0),
            depths_mm,
        }
    }
}

/// One indicator over every simulated depth (ascending).
fn series(study: &Reproduction, f: impl Fn(&DepthResponse) -> f64) -> Vec<f64> {
    study.responses.iter().map(f).collect()
}

/// The least-squares line and quadratic of `y` over `depths_mm`.
fn fits(depths_mm: &[f64], y: &[f64]) -> (Option<PolynomialFit>, Option<PolynomialFit>) {
    (
        PolynomialFit::fit(depths_mm, y, 1),
        PolynomialFit::fit(depths_mm, y, 2),
    )
}

/// R^2 of a fit, NaN without one.
fn r2(fit: &Option<PolynomialFit>) -> f64 {
    fit.as_ref().map_or(f64::NAN, |f| f.r_squared)
}

/// Fig. 7, 9: the mean mesh stiffness and the cracked pair's mean stiffness fall with depth.
pub fn stiffness_falls_with_depth(study: &Reproduction) -> Claim {
    let DepthAxis {
        depths_mm, deepest, ..
    } = DepthAxis::of(study);
    let mesh: Vec<f64> = study
        .stiffness
        .iter()
        .map(|s| s.mean_mesh_n_per_m)
        .collect();
    let pair: Vec<f64> = study
        .stiffness
        .iter()
        .map(|s| s.cracked_pair_mean_n_per_m)
        .collect();
    let falls = strictly_decreasing(&mesh) && strictly_decreasing(&pair);
    Claim {
        id: "stiffness_falls_with_depth",
        paper: "Fig. 7, 9: the mesh stiffness decreases when the crack appears, the more the deeper the crack",
        criterion: "mean mesh stiffness over a revolution and mean cracked-pair stiffness over its contact both strictly decrease over the depth grid".into(),
        holds: falls,
        finding: format!(
            "at {:.2} mm the cracked pair's mean stiffness over its meshing period is {:.1} % below healthy, the mesh's mean over a revolution {:.2} %",
            depths_mm[deepest],
            study.pair_reduction_pct(deepest),
            study.mesh_reduction_pct(deepest)
        ),
        evidence: json!({
            "depth_mm": depths_mm,
            "mesh_mean_reduction_pct": (0..depths_mm.len()).map(|i| study.mesh_reduction_pct(i)).collect::<Vec<_>>(),
            "cracked_pair_mean_reduction_pct": (0..depths_mm.len()).map(|i| study.pair_reduction_pct(i)).collect::<Vec<_>>(),
        }),
    }
}

/// Fig. 7, 8: the cracked pair loses most stiffness where the cracked tooth enters contact.
pub fn largest_loss_at_cracked_tooth_entry(study: &Reproduction) -> Claim {
    let healthy = study.index_of(0.0);
    let healthy_curve = &study.stiffness[healthy].cracked_pair;
    let mut entry_rows = Vec::new();
    let mut entry_holds = true;
    for s in study
        .stiffness
        .iter()
        .filter(|s| s.depth_m > 0.0 && !s.cracked_pair.is_empty())
    {
        let (mut best_abs, mut best_rel) = ((0.0, f64::MIN), (0.0, f64::MIN));
        for (&(angle, k), &(_, k0)) in s.cracked_pair.iter().zip(healthy_curve) {
            let loss = k0 - k;
            if loss > best_abs.1 {
                best_abs = (angle, loss);
            }
            if loss / k0 > best_rel.1 {
                best_rel = (angle, loss / k0);
            }
        }
        // "At the entry": within the first pair-in-double-contact stretch after entry.
        let entry_zone_deg = 0.1 * study.pair_contact_deg;
        entry_holds &= best_rel.0 <= entry_zone_deg;
        entry_rows.push(json!({
            "depth_mm": s.depth_m * 1e3,
            "largest_absolute_loss_at_deg": best_abs.0,
            "largest_absolute_loss_n_per_m": best_abs.1,
            "largest_relative_loss_at_deg": best_rel.0,
            "largest_relative_loss_pct": 100.0 * best_rel.1,
            "loss_at_entry_pct": 100.0 * (1.0 - s.cracked_pair[0].1 / healthy_curve[0].1),
            "loss_at_exit_pct": 100.0 * (1.0 - s.cracked_pair.last().map_or(f64::NAN, |p| p.1) / healthy_curve.last().map_or(f64::NAN, |p| p.1)),
        }));
    }
    Claim {
        id: "largest_loss_at_cracked_tooth_entry",
        paper: "Fig. 7, 8: the stiffness reduction is most noticeable when the cracked tooth begins to mesh",
        criterion: format!(
            "for every cracked paper depth, the largest relative loss of the cracked pair's stiffness lies in the first 10 % of its contact (driver angle <= {:.2} deg after entry)",
            0.1 * study.pair_contact_deg
        ),
        holds: entry_holds && !entry_rows.is_empty(),
        finding: entry_rows
            .last()
            .map(|r| {
                format!(
                    "at {} mm the loss is {:.1} % at entry and {:.1} % at exit; largest relative loss at {:.2} deg after entry",
                    r["depth_mm"], r["loss_at_entry_pct"].as_f64().unwrap_or(f64::NAN),
                    r["loss_at_exit_pct"].as_f64().unwrap_or(f64::NAN),
                    r["largest_relative_loss_at_deg"].as_f64().unwrap_or(f64::NAN)
                )
            })
            .unwrap_or_default(),
        evidence: json!(entry_rows),
    }
}

/// Fig. 10: the crack adds one impulse per revolution of the cracked gear.
pub fn impulses_once_per_cracked_gear_revolution(study: &Reproduction) -> Claim {
    let healthy = study.index_of(0.0);
    let fs = study.responses[healthy].sample_rate_hz;
    let per_revolution = (fs / study.shaft_frequency_hz).round() as usize;
    let paper_deepest = study.index_of(
        study
            .params
            .paper_depths_m
            .iter()
            .copied()
            .fold(0.0, f64::max),
    );
    let residual: Vec<f64> = study.responses[paper_deepest]
        .displacement_y_m
        .iter()
        .zip(&study.responses[healthy].displacement_y_m)
        .map(|(c, h)| c - h)
        .collect();
    let times = impulse_times_s(&residual, per_revolution, fs);
    let intervals: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let mesh_samples = (fs / study.mesh_frequency_hz).round() as usize;
    let period = dominant_period_samples(&residual, 2 * mesh_samples, 2 * per_revolution - 1);
    let period_s = period.map(|p| p as f64 / fs);
    let expected = 1.0 / study.shaft_frequency_hz;
    let impulse_holds = study.responses[paper_deepest].depth_m > 0.0
        && period_s.is_some_and(|p| (p - expected).abs() <= 0.5 / fs)
        && intervals.iter().all(|i| (i - expected).abs() <= 0.5 / fs);
    let impulse_size: Vec<serde_json::Value> = study
        .responses
        .iter()
        .filter(|r| study.is_paper_depth(r.depth_m))
        .map(|r| {
            let res: Vec<f64> = r
                .displacement_y_m
                .iter()
                .zip(&study.responses[healthy].displacement_y_m)
                .map(|(c, h)| c - h)
                .collect();
            let peak = res.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            json!({
                "depth_mm": r.depth_m * 1e3,
                "peak_change_of_y_m": peak,
                "peak_change_over_healthy_rms": peak / study.responses[healthy].displacement.rms,
            })
        })
        .collect();
    Claim {
        id: "impulses_once_per_cracked_gear_revolution",
        paper: "Fig. 10: impulses appear in the pinion's y displacement, 0.025 s apart (one revolution of the cracked gear)",
        criterion: format!(
            "for the deepest paper depth, the residual y(q) - y(0) repeats with the period {expected} s (autocorrelation maximum for lags 2 mesh periods .. 2 revolutions) and its largest peak recurs once per revolution, {expected} s apart"
        ),
        holds: impulse_holds,
        finding: format!(
            "dominant period of the residual {} s; intervals between the per-revolution peaks {:?} s",
            period_s.map_or("none".into(), |p| format!("{p:.5}")),
            intervals
                .iter()
                .map(|i| (i * 1e6).round() / 1e6)
                .collect::<Vec<_>>()
        ),
        evidence: json!({
            "depth_mm": study.responses[paper_deepest].depth_m * 1e3,
            "dominant_period_s": period_s,
            "impulse_times_s": times,
            "impulse_size": impulse_size,
        }),
    }
}

/// Fig. 11, 12: the first mesh harmonics barely change with the crack.
pub fn first_mesh_harmonics_barely_change(study: &Reproduction) -> Claim {
    let healthy = study.index_of(0.0);
    let spectrum = study.index_of(study.params.spectrum_depth_m);
    let h = &study.responses[healthy];
    let c = &study.responses[spectrum];
    let changes = |a: &SignalIndicators, b: &SignalIndicators| -> Vec<f64> {
        a.harmonics
            .iter()
            .zip(&b.harmonics)
            .map(|(x, y)| 100.0 * (y - x) / x)
            .collect()
    };
    let disp_changes = changes(&h.displacement, &c.displacement);
    let accel_changes = changes(&h.accel, &c.accel);
    let harmonics_hold = disp_changes
        .iter()
        .chain(&accel_changes)
        .all(|p| p.abs() < 100.0 * HARMONIC_CHANGE_LIMIT);
    Claim {
        id: "first_mesh_harmonics_barely_change",
        paper: "Fig. 11, 12: the amplitudes of the first three mesh harmonics are largely unaffected by the crack",
        criterion: format!(
            "each of the first {} mesh-harmonic amplitudes of the y displacement and y acceleration changes by less than {} % between 0 and {} mm",
            study.params.harmonics,
            100.0 * HARMONIC_CHANGE_LIMIT,
            c.depth_m * 1e3
        ),
        holds: harmonics_hold,
        finding: format!(
            "changes at {} mm: displacement {:?} %, acceleration {:?} %",
            c.depth_m * 1e3,
            disp_changes
                .iter()
                .map(|v| (v * 100.0).round() / 100.0)
                .collect::<Vec<_>>(),
            accel_changes
                .iter()
                .map(|v| (v * 100.0).round() / 100.0)
                .collect::<Vec<_>>()
        ),
        evidence: json!({
            "depth_mm": c.depth_m * 1e3,
            "displacement_harmonics_healthy_m": h.displacement.harmonics,
            "displacement_harmonics_cracked_m": c.displacement.harmonics,
            "accel_harmonics_healthy_mps2": h.accel.harmonics,
            "accel_harmonics_cracked_mps2": c.accel.harmonics,
            "displacement_change_pct": disp_changes,
            "accel_change_pct": accel_changes,
        }),
    }
}

/// Fig. 13: sidebands n f_mesh +- k f_shaft appear with the crack and grow with depth.
pub fn sidebands_appear_and_grow(study: &Reproduction) -> Claim {
    let DepthAxis {
        depths_mm,
        healthy,
        deepest,
    } = DepthAxis::of(study);
    let spectrum = study.index_of(study.params.spectrum_depth_m);
    let c = &study.responses[spectrum];
    let disp_sb: Vec<f64> = study
        .responses
        .iter()
        .map(|r| r.displacement.sideband_sum)
        .collect();
    let accel_sb: Vec<f64> = study
        .responses
        .iter()
        .map(|r| r.accel.sideband_sum)
        .collect();
    let disp_sb_rel: Vec<f64> = study
        .responses
        .iter()
        .map(|r| r.displacement.sideband_sum / r.displacement.harmonics[0])
        .collect();
    let accel_sb_rel: Vec<f64> = study
        .responses
        .iter()
        .map(|r| r.accel.sideband_sum / r.accel.harmonics[0])
        .collect();
    // "Appear": absent (below 1e-6 of the fundamental: rounding) when healthy, and above 1e-3
    // of it at the spectrum depth.
    let appear = disp_sb_rel[healthy] < 1e-6
        && accel_sb_rel[healthy] < 1e-6
        && disp_sb_rel[spectrum] > 1e-3
        && accel_sb_rel[spectrum] > 1e-3;
    let grow = strictly_increasing(&disp_sb) && strictly_increasing(&accel_sb);
    Claim {
        id: "sidebands_appear_and_grow",
        paper: "Fig. 13: sidebands around the mesh frequency and its harmonics appear with the crack",
        criterion: format!(
            "sum of the sidebands n f_mesh +- k f_shaft (n = 1..{}, k = 1..{}, f_shaft = {} Hz) is below 1e-6 of the fundamental when healthy, above 1e-3 of it at {} mm, and strictly increases over the depth grid, for both signals",
            study.params.harmonics,
            study.params.sideband_orders,
            study.shaft_frequency_hz,
            c.depth_m * 1e3
        ),
        holds: appear && grow,
        finding: format!(
            "sideband sum / fundamental: healthy {:.1e} (displacement) and {:.1e} (acceleration); at {} mm {:.3} and {:.3}; at {:.2} mm {:.3} and {:.3}",
            disp_sb_rel[healthy],
            accel_sb_rel[healthy],
            c.depth_m * 1e3,
            disp_sb_rel[spectrum],
            accel_sb_rel[spectrum],
            depths_mm[deepest],
            disp_sb_rel[deepest],
            accel_sb_rel[deepest]
        ),
        evidence: json!({
            "depth_mm": depths_mm,
            "displacement_sideband_sum_m": disp_sb,
            "accel_sideband_sum_mps2": accel_sb,
            "displacement_sideband_over_fundamental": disp_sb_rel,
            "accel_sideband_over_fundamental": accel_sb_rel,
            "strictly_increasing": grow,
        }),
    }
}

/// Fig. 14: RMS grows linearly with the depth.
pub fn rms_linear_in_depth(study: &Reproduction) -> Claim {
    let DepthAxis {
        depths_mm,
        healthy,
        deepest,
    } = DepthAxis::of(study);
    let rms_disp = series(study, |r| r.displacement.rms);
    let rms_accel = series(study, |r| r.accel.rms);
    let (lin_d, quad_d) = fits(&depths_mm, &rms_disp);
    let (lin_a, quad_a) = fits(&depths_mm, &rms_accel);
    let rms_linear = r2(&lin_d) >= LINEAR_R2_LIMIT && r2(&lin_a) >= LINEAR_R2_LIMIT;
    // The same fits over the paper's depth range only (its deepest crack and shallower).
    let paper_max_mm = 1e3
        * study
            .params
            .paper_depths_m
            .iter()
            .copied()
            .fold(0.0, f64::max);
    let in_paper_range = depths_mm
        .iter()
        .take_while(|d| **d <= paper_max_mm + 1e-9)
        .count();
    let paper_fit = |y: &[f64], degree| {
        PolynomialFit::fit(&depths_mm[..in_paper_range], &y[..in_paper_range], degree)
    };
    let paper_lin_d = paper_fit(&rms_disp, 1);
    let paper_lin_a = paper_fit(&rms_accel, 1);
    Claim {
        id: "rms_linear_in_depth",
        paper: "Fig. 14: RMS appears to vary linearly with the crack depth",
        criterion: format!(
            "a straight line fitted to RMS(q) over the depth grid ({} depths, 0-{:.2} mm) reaches R^2 >= {} for both the y displacement and the y acceleration",
            depths_mm.len(),
            depths_mm[deepest],
            LINEAR_R2_LIMIT
        ),
        holds: rms_linear,
        finding: format!(
            "displacement RMS {:.4e} -> {:.4e} m (+{:.2} %), line R^2 = {:.4}, quadratic R^2 = {:.4}; acceleration RMS {:.4} -> {:.4} m/s^2 (+{:.2} %), line R^2 = {:.4}, quadratic R^2 = {:.4}; over the paper's range 0-{} mm only ({} depths), line R^2 = {:.4} (displacement) and {:.4} (acceleration)",
            rms_disp[healthy],
            rms_disp[deepest],
            100.0 * (rms_disp[deepest] / rms_disp[healthy] - 1.0),
            r2(&lin_d),
            r2(&quad_d),
            rms_accel[healthy],
            rms_accel[deepest],
            100.0 * (rms_accel[deepest] / rms_accel[healthy] - 1.0),
            r2(&lin_a),
            r2(&quad_a),
            paper_max_mm,
            in_paper_range,
            r2(&paper_lin_d),
            r2(&paper_lin_a)
        ),
        evidence: json!({
            "depth_mm": depths_mm,
            "rms_displacement_m": rms_disp,
            "rms_accel_mps2": rms_accel,
            "displacement_line": lin_d,
            "displacement_quadratic": quad_d,
            "accel_line": lin_a,
            "accel_quadratic": quad_a,
            "paper_range_max_mm": paper_max_mm,
            "paper_range_displacement_line": paper_lin_d,
            "paper_range_accel_line": paper_lin_a,
            "increasing": strictly_increasing(&rms_disp) && strictly_increasing(&rms_accel),
        }),
    }
}

/// Fig. 14: kurtosis rises suddenly (quadratically) at severe cracks.
pub fn kurtosis_sudden_at_severe_cracks(study: &Reproduction) -> Claim {
    let DepthAxis {
        depths_mm,
        healthy,
        deepest,
    } = DepthAxis::of(study);
    let kurt_disp = series(study, |r| r.displacement.kurtosis);
    let kurt_accel = series(study, |r| r.accel.kurtosis);
    let (klin_d, kquad_d) = fits(&depths_mm, &kurt_disp);
    let (klin_a, kquad_a) = fits(&depths_mm, &kurt_accel);
    // "Sudden at severe cracks": the rise is concentrated in the deeper half of the grid (at
    // least twice the rise over the shallower half) and a quadratic fits clearly better than a
    // line (R^2 gain >= 0.05, or line R^2 < 0.9).
    let half_depth = 0.5 * depths_mm[deepest];
    let middle = study.index_of(half_depth * 1e-3);
    let rises = |k: &[f64]| (k[middle] - k[healthy], k[deepest] - k[middle]);
    let sudden = |k: &[f64], lin: &Option<PolynomialFit>, quad: &Option<PolynomialFit>| {
        let (shallow, deep) = rises(k);
        deep > 0.0 && deep >= 2.0 * shallow.abs() && (r2(quad) - r2(lin) >= 0.05 || r2(lin) < 0.9)
    };
    let kurt_holds =
        sudden(&kurt_disp, &klin_d, &kquad_d) && sudden(&kurt_accel, &klin_a, &kquad_a);
    let fmt_depth = |d: Option<f64>| d.map_or("never".to_owned(), |d| format!("{d:.2} mm"));
    Claim {
        id: "kurtosis_sudden_at_severe_cracks",
        paper: "Fig. 14: kurtosis rises suddenly when the crack becomes severe, seemingly quadratically in the depth",
        criterion: format!(
            "the kurtosis rise from {:.2} to {:.2} mm is at least twice its change from 0 to {:.2} mm, and a quadratic fits it better than a line (R^2 gain >= 0.05, or line R^2 < 0.9), for both signals",
            depths_mm[middle], depths_mm[deepest], depths_mm[middle]
        ),
        holds: kurt_holds,
        finding: format!(
            "displacement kurtosis {:.3} (healthy) -> {:.3} at {:.2} mm (rise {:.3} over the shallow half, {:.3} over the deep half), departs by 1 % at {}, by 5 % at {}, line R^2 = {:.3}, quadratic R^2 = {:.3}; acceleration kurtosis {:.3} -> {:.3} (rise {:.3}, then {:.3}), departs by 1 % at {}, by 5 % at {}, line R^2 = {:.3}, quadratic R^2 = {:.3}",
            kurt_disp[healthy],
            kurt_disp[deepest],
            depths_mm[deepest],
            rises(&kurt_disp).0,
            rises(&kurt_disp).1,
            fmt_depth(departure_depth(&depths_mm, &kurt_disp, 0.01)),
            fmt_depth(departure_depth(&depths_mm, &kurt_disp, 0.05)),
            r2(&klin_d),
            r2(&kquad_d),
            kurt_accel[healthy],
            kurt_accel[deepest],
            rises(&kurt_accel).0,
            rises(&kurt_accel).1,
            fmt_depth(departure_depth(&depths_mm, &kurt_accel, 0.01)),
            fmt_depth(departure_depth(&depths_mm, &kurt_accel, 0.05)),
            r2(&klin_a),
            r2(&kquad_a)
        ),
        evidence: json!({
            "depth_mm": depths_mm,
            "kurtosis_displacement": kurt_disp,
            "kurtosis_accel": kurt_accel,
            "displacement_departs_1pct_at_mm": departure_depth(&depths_mm, &kurt_disp, 0.01),
            "displacement_departs_5pct_at_mm": departure_depth(&depths_mm, &kurt_disp, 0.05),
            "accel_departs_1pct_at_mm": departure_depth(&depths_mm, &kurt_accel, 0.01),
            "accel_departs_5pct_at_mm": departure_depth(&depths_mm, &kurt_accel, 0.05),
            "displacement_line": klin_d,
            "displacement_quadratic": kquad_d,
            "accel_line": klin_a,
            "accel_quadratic": kquad_a,
        }),
    }
}

/// Sec. 4: RMS and kurtosis both increase as the crack grows.
pub fn rms_and_kurtosis_grow_with_depth(study: &Reproduction) -> Claim {
    let healthy = study.index_of(0.0);
    let rms_disp = series(study, |r| r.displacement.rms);
    let rms_accel = series(study, |r| r.accel.rms);
    let kurt_disp = series(study, |r| r.displacement.kurtosis);
    let kurt_accel = series(study, |r| r.accel.kurtosis);
    let grows = strictly_increasing(&rms_disp)
        && strictly_increasing(&rms_accel)
        && strictly_increasing(&kurt_disp)
        && strictly_increasing(&kurt_accel);
    Claim {
        id: "rms_and_kurtosis_grow_with_depth",
        paper: "Sec. 4: RMS and kurtosis are sensitive to the crack depth, both increasing as the crack grows",
        criterion: "RMS and kurtosis of both signals strictly increase over the depth grid".into(),
        holds: grows,
        finding: format!(
            "strictly increasing: RMS displacement {}, RMS acceleration {}, kurtosis displacement {}, kurtosis acceleration {}",
            strictly_increasing(&rms_disp),
            strictly_increasing(&rms_accel),
            strictly_increasing(&kurt_disp),
            strictly_increasing(&kurt_accel)
        ),
        evidence: json!({ "healthy_rms_displacement_m": rms(&study.responses[healthy].displacement_y_m) }),
    }
}

fn strictly_decreasing(values: &[f64]) -> bool {
    values.windows(2).all(|w| w[1] < w[0])
}

fn strictly_increasing(values: &[f64]) -> bool {
    values.windows(2).all(|w| w[1] > w[0])
}

/// Relative change |b - a| / |a|.
fn relative_change(a: f64, b: f64) -> f64 {
    (b - a).abs() / a.abs()
}

/// Per revolution of the cracked gear, the time of the largest |r| of the residual
/// `r = y_cracked - y_healthy`; returns those instants (s after settling).
pub fn impulse_times_s(residual: &[f64], samples_per_revolution: usize, fs: f64) -> Vec<f64> {
    residual
        .chunks_exact(samples_per_revolution.max(1))
        .enumerate()
        .map(|(k, chunk)| {
            let peak = chunk
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .map_or(0, |(i, _)| i);
            (k * samples_per_revolution + peak) as f64 / fs
        })
        .collect()
}

/// The lag (samples) in `min_lag..=max_lag` at which the autocorrelation of the mean-removed
/// `x` is largest.
pub fn dominant_period_samples(x: &[f64], min_lag: usize, max_lag: usize) -> Option<usize> {
    let x = super::reproduction::mean_removed(x);
    (min_lag..=max_lag.min(x.len().saturating_sub(1)))
        .map(|lag| {
            let sum: f64 = x[..x.len() - lag]
                .iter()
                .zip(&x[lag..])
                .map(|(a, b)| a * b)
                .sum();
            (lag, sum / (x.len() - lag) as f64)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(lag, _)| lag)
}

/// First depth (ascending) at which `values` departs from `values[0]` by more than
/// `fraction` of it.
fn departure_depth(depths: &[f64], values: &[f64], fraction: f64) -> Option<f64> {
    depths
        .iter()
        .zip(values)
        .find(|(_, v)| relative_change(values[0], **v) > fraction)
        .map(|(d, _)| *d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pulse train with period P has its autocorrelation maximum at P, and one peak per
    /// period of P samples (definition of periodicity).
    #[test]
    fn impulse_period_of_a_pulse_train() {
        let period = 50;
        let x: Vec<f64> = (0..1000)
            .map(|n| {
                if n % period == 7 {
                    1.0
                } else {
                    0.01 * ((n % 5) as f64)
                }
            })
            .collect();
        assert_eq!(dominant_period_samples(&x, 10, 99), Some(period));
        let times = impulse_times_s(&x, period, 1000.0);
        assert_eq!(times.len(), 20);
        assert!(
            times
                .windows(2)
                .all(|w| ((w[1] - w[0]) - 0.05).abs() < 1e-12)
        );
        assert!((times[0] - 0.007).abs() < 1e-12);
    }
}
