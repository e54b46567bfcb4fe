//! The study's outputs as data: each of the paper's figures as its charts (drawn by
//! [`super::plot`]) and its tables, the summary table and the claims document. Nothing here
//! draws or opens a file; [`Table::write_csv`] writes into the writer it is given.

use std::io::Write;

use super::housing::{HousingDepth, HousingStudy, WindowStats};
use super::plot::{Chart, Series};
use super::reproduction::{DepthResponse, DepthStiffness, PolynomialFit, Reproduction, grid};
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::signal::AmplitudeSpectrum;

/// One figure: its panels, stacked vertically, and the tables of its data.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem, e.g. `fig07_mesh_stiffness`: the picture is `<stem>.png` and `<stem>.svg`.
    pub stem: &'static str,
    /// The panels, top to bottom.
    pub charts: Vec<Chart>,
    /// Picture width, pixels.
    pub width_px: u32,
    /// Picture height, pixels.
    pub height_px: u32,
    /// The figure's data (none where the summary table already holds it).
    pub tables: Vec<Table>,
}

/// How the numbers of a column are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellFormat {
    /// An abscissa (angle, time, frequency) to 1e-9 without float noise or trailing zeros.
    Abscissa,
    /// A depth in mm to 1e-6 without float noise or trailing zeros.
    Depth,
    /// A whole number (a flag 0/1).
    Integer,
    /// Scientific notation, exact (Rust's `{:e}`: shortest text that reads back the same).
    Scientific,
}

impl CellFormat {
    fn format(self, v: f64) -> String {
        match self {
            CellFormat::Abscissa => format_abscissa(v),
            CellFormat::Depth => format_number(v),
            CellFormat::Integer => format!("{}", v as i64),
            CellFormat::Scientific => format!("{v:e}"),
        }
    }
}

/// One column of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Header text.
    pub name: String,
    /// How its numbers are written.
    pub format: CellFormat,
    /// One value per row.
    pub values: Vec<f64>,
}

impl Column {
    pub(crate) fn new(name: impl Into<String>, format: CellFormat, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            format,
            values,
        }
    }
}

/// A table of equally long columns, written as CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// File name, e.g. `fig07_mesh_stiffness.csv`.
    pub file_name: String,
    /// The columns, left to right.
    pub columns: Vec<Column>,
}

impl Table {
    /// Writes the header row and one row per value of the first column.
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let header: Vec<&str> = self.columns.iter().map(|c| c.name.as_str()).collect();
        writeln!(out, "{}", header.join(","))?;
        let rows = self.columns.first().map_or(0, |c| c.values.len());
        for row in 0..rows {
            for (i, column) in self.columns.iter().enumerate() {
                let separator = if i == 0 { "" } else { "," };
                write!(
                    out,
                    "{separator}{}",
                    column.format.format(column.values[row])
                )?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

/// Columns of `reproduction.csv`, in order.
pub const SUMMARY_COLUMNS: [&str; 24] = [
    "depth_mm",
    "paper_depth",
    "mesh_mean_stiffness_n_per_m",
    "mesh_mean_reduction_pct",
    "cracked_pair_mean_stiffness_n_per_m",
    "cracked_pair_mean_reduction_pct",
    "rms_disp_y_m",
    "kurtosis_disp_y",
    "rms_accel_y_mps2",
    "kurtosis_accel_y",
    "disp_h1_m",
    "disp_h2_m",
    "disp_h3_m",
    "accel_h1_mps2",
    "accel_h2_mps2",
    "accel_h3_mps2",
    "disp_sb_h1_minus1_m",
    "disp_sb_h1_plus1_m",
    "accel_sb_h1_minus1_mps2",
    "accel_sb_h1_plus1_mps2",
    "disp_sideband_sum_m",
    "accel_sideband_sum_mps2",
    "disp_sideband_sum_over_h1",
    "accel_sideband_sum_over_h1",
];

/// The paper's Figures 7-14 from `study`, run with `config`, in the order they are written.
pub fn figures(study: &Reproduction, config: &GearboxConfig) -> Vec<Figure> {
    let paper = paper_indices(study);
    vec![
        fig07_mesh_stiffness(study, config, &paper),
        fig08_cracked_pair_stiffness(study, config, &paper),
        fig09_mean_stiffness_reduction(study, config),
        fig10_driver_y_displacement(study, config, &paper),
        fig11_12_spectra(study),
        fig13_sideband_zoom(study),
        fig14_rms_kurtosis(study),
    ]
    .into_iter()
    .chain(study.housing.as_ref().into_iter().flat_map(|h| {
        [
            housing_spectra(study, h),
            housing_indicator_trends(study, h),
        ]
    }))
    .collect()
}

/// Highest frequency of the housing spectra figure, Hz (the sensors' useful band).
pub const HOUSING_SPECTRUM_MAX_HZ: f64 = 5000.0;

/// The housing figure: housing sensor vs gear-body spectrum, healthy and at the spectrum
/// depth, 0-5 kHz, and a zoom on the sidebands of the fundamental on the housing.
fn housing_spectra(study: &Reproduction, h: &HousingStudy) -> Figure {
    let healthy = &h.depths[h.index_of(0.0)];
    let cracked = &h.depths[h.index_of(study.params.spectrum_depth_m)];
    let top = HOUSING_SPECTRUM_MAX_HZ.min(healthy.sample_rate_hz / 2.0);
    let mut charts = Vec::new();
    for d in [healthy, cracked] {
        let label = if d.depth_m == 0.0 {
            "healthy, q0 = 0 mm".to_owned()
        } else {
            mm_label(d.depth_m)
        };
        charts.push(with_legend_room(
            log_chart(
                format!(
                    "Housing: {} sensor y at the driver bearing (noise included) vs the driver gear body's y, {label}",
                    h.sensor
                ),
                "amplitude of a_y [m/s^2]",
                vec![
                    spectrum_series(&d.gear_body_spectrum, 1.0, 0.0, top, "gear body (point samples)".into()),
                    spectrum_series(&d.housing_spectrum, 1.0, 0.0, top, "housing sensor".into()),
                ],
                (0.0, top),
            ),
            0.25,
        ));
    }
    let span_hz = (study.params.sideband_orders as f64 + 3.0) * study.shaft_frequency_hz;
    // Zoom on the harmonic whose sidebands on the housing are strongest at the spectrum depth.
    let orders = study.params.sideband_orders as i32;
    let sideband_sum = |n: usize| -> f64 {
        (-orders..=orders)
            .filter(|&k| k != 0)
            .map(|k| {
                let f =
                    n as f64 * study.mesh_frequency_hz + f64::from(k) * study.shaft_frequency_hz;
                cracked.housing_spectrum.amplitude_at(f).unwrap_or(0.0)
            })
            .sum()
    };
    let n = (1..=study.params.harmonics)
        .filter(|&n| n as f64 * study.mesh_frequency_hz + span_hz <= top)
        .max_by(|&a, &b| sideband_sum(a).total_cmp(&sideband_sum(b)))
        .unwrap_or(1);
    let centre = n as f64 * study.mesh_frequency_hz;
    let (lo, hi) = (centre - span_hz, centre + span_hz);
    charts.push(with_legend_room(
        log_chart(
            format!(
                "Housing sensor y around {n} x f_mesh = {centre} Hz (the harmonic with the strongest sidebands): sidebands at +- k x {} Hz",
                study.shaft_frequency_hz
            ),
            "amplitude of a_y [m/s^2]",
            vec![
                spectrum_series(
                    &cracked.housing_spectrum,
                    1.0,
                    lo,
                    hi,
                    mm_label(cracked.depth_m),
                ),
                spectrum_series(
                    &healthy.housing_spectrum,
                    1.0,
                    lo,
                    hi,
                    "healthy, q0 = 0 mm".into(),
                ),
            ],
            (lo, hi),
        ),
        0.2,
    ));
    let bins: Vec<usize> = (0..healthy.housing_spectrum.amplitudes.len())
        .filter(|&k| healthy.housing_spectrum.frequency_hz(k) <= top + 1e-9)
        .collect();
    let column = |name: String, s: &AmplitudeSpectrum| {
        Column::new(
            name,
            CellFormat::Scientific,
            bins.iter().map(|&k| s.amplitudes[k]).collect(),
        )
    };
    let table = Table {
        file_name: "housing_spectra.csv".into(),
        columns: vec![
            Column::new(
                "frequency_hz",
                CellFormat::Abscissa,
                bins.iter()
                    .map(|&k| healthy.housing_spectrum.frequency_hz(k))
                    .collect(),
            ),
            column(
                depth_column("gear_body_accel_amplitude", 0.0, "mps2"),
                &healthy.gear_body_spectrum,
            ),
            column(
                depth_column("gear_body_accel_amplitude", cracked.depth_m, "mps2"),
                &cracked.gear_body_spectrum,
            ),
            column(
                depth_column("housing_accel_amplitude", 0.0, "mps2"),
                &healthy.housing_spectrum,
            ),
            column(
                depth_column("housing_accel_amplitude", cracked.depth_m, "mps2"),
                &cracked.housing_spectrum,
            ),
        ],
    };
    Figure {
        stem: "housing_spectra",
        charts,
        width_px: 1400,
        height_px: 1200,
        tables: vec![table],
    }
}

/// Columns of `housing_indicators.csv`, in order.
pub const HOUSING_COLUMNS: [&str; 25] = [
    "depth_mm",
    "paper_depth",
    "windows",
    "rms_mean_mps2",
    "kurtosis_mean",
    "fm4_mean",
    "fm4_min",
    "fm4_max",
    "na4_mean",
    "na4_min",
    "na4_max",
    "record_rms_mps2",
    "record_kurtosis",
    "h1_mps2",
    "h2_mps2",
    "h3_mps2",
    "sb_h1_minus1_mps2",
    "sb_h1_plus1_mps2",
    "sideband_sum_mps2",
    "sideband_sum_over_h1",
    "gear_body_rms_mps2",
    "gear_body_sideband_sum_over_h1",
    "tsa_peak_offset_deg",
    "tsa_peak_over_residual_rms",
    "revolutions_peak_in_window_share",
];

/// `housing_indicators.csv`: one row per depth of the housing study ([`HOUSING_COLUMNS`]).
pub fn housing_table(study: &Reproduction, h: &HousingStudy) -> Table {
    let per = |f: &dyn Fn(&HousingDepth) -> f64| -> Vec<f64> { h.depths.iter().map(f).collect() };
    let harmonic = |v: &[f64], n: usize| v.get(n).copied().unwrap_or(f64::NAN);
    let values: [Vec<f64>; 25] = [
        per(&|d| d.depth_m * 1e3),
        per(&|d| f64::from(u8::from(study.is_paper_depth(d.depth_m)))),
        per(&|d| d.windows as f64),
        per(&|d| d.rms.mean),
        per(&|d| d.kurtosis.mean),
        per(&|d| d.fm4.mean),
        per(&|d| d.fm4.min),
        per(&|d| d.fm4.max),
        per(&|d| d.na4.mean),
        per(&|d| d.na4.min),
        per(&|d| d.na4.max),
        per(&|d| d.housing.rms),
        per(&|d| d.housing.kurtosis),
        per(&|d| harmonic(&d.housing.harmonics, 0)),
        per(&|d| harmonic(&d.housing.harmonics, 1)),
        per(&|d| harmonic(&d.housing.harmonics, 2)),
        per(&|d| d.housing.first_sidebands[0]),
        per(&|d| d.housing.first_sidebands[1]),
        per(&|d| d.housing.sideband_sum),
        per(&|d| d.housing.sideband_sum / harmonic(&d.housing.harmonics, 0)),
        per(&|d| d.gear_body.rms),
        per(&|d| d.gear_body.sideband_sum / harmonic(&d.gear_body.harmonics, 0)),
        per(&|d| (d.impulse.tsa_peak_deg - d.impulse.cracked_entry_deg + 540.0) % 360.0 - 180.0),
        per(&|d| d.impulse.tsa_peak_over_residual_rms),
        per(&|d| d.impulse.revolutions_peak_in_window as f64 / d.impulse.revolutions.max(1) as f64),
    ];
    Table {
        file_name: "housing_indicators.csv".into(),
        columns: HOUSING_COLUMNS
            .iter()
            .zip(values)
            .enumerate()
            .map(|(i, (name, values))| {
                let format = match i {
                    0 => CellFormat::Depth,
                    1 | 2 => CellFormat::Integer,
                    _ => CellFormat::Scientific,
                };
                Column::new(*name, format, values)
            })
            .collect(),
    }
}

/// Indicator trends against depth on the housing sensor: RMS, kurtosis, FM4 and NA4 (mean,
/// min and max over the windows, with the monitor's and the proposed thresholds), sidebands.
fn housing_indicator_trends(study: &Reproduction, h: &HousingStudy) -> Figure {
    let points = |f: &dyn Fn(&HousingDepth) -> f64| -> Vec<(f64, f64)> {
        h.depths.iter().map(|d| (d.depth_m * 1e3, f(d))).collect()
    };
    let top = h.depths.last().map_or(1.0, |d| d.depth_m * 1e3);
    let level = |label: String, v: f64| Series {
        label,
        points: vec![(0.0, v), (top, v)],
    };
    let spread = |name: &str,
                  pick: fn(&HousingDepth) -> WindowStats,
                  node: Option<(f64, f64)>,
                  proposed: (f64, f64)| {
        let mut series = vec![
            Series {
                label: format!("{name}, mean of the windows"),
                points: points(&|d| pick(d).mean),
            },
            Series {
                label: "smallest window".into(),
                points: points(&|d| pick(d).min),
            },
            Series {
                label: "largest window".into(),
                points: points(&|d| pick(d).max),
            },
        ];
        if let Some((warn, error)) = node {
            series.push(level(format!("node WARN {warn}"), warn));
            series.push(level(format!("node ERROR {error}"), error));
        }
        series.push(level(
            format!("proposed WARN {:.3}", proposed.0),
            proposed.0,
        ));
        series.push(level(
            format!("proposed ERROR {:.3}", proposed.1),
            proposed.1,
        ));
        with_legend_room(
            Chart::new(
                &format!("Housing sensor: {name} against crack depth"),
                "crack depth q0 [mm]",
                &format!("{name} [-]"),
                series,
            ),
            0.45,
        )
    };
    let t = h.params.node_thresholds;
    let charts = vec![
        Chart::new(
            "Housing sensor: RMS of the y acceleration against crack depth (mean of the windows)",
            "crack depth q0 [mm]",
            "RMS of a_y [m/s^2]",
            vec![Series {
                label: "housing".into(),
                points: points(&|d| d.rms.mean),
            }],
        ),
        Chart::new(
            "Housing sensor: kurtosis of the y acceleration against crack depth (mean of the windows)",
            "crack depth q0 [mm]",
            "kurtosis of a_y [-]",
            vec![Series {
                label: "housing".into(),
                points: points(&|d| d.kurtosis.mean),
            }],
        ),
        spread(
            "FM4",
            |d| d.fm4,
            t.map(|t| (t.fm4_warn, t.fm4_error)),
            (h.fm4_proposed.warn, h.fm4_proposed.error),
        ),
        spread(
            "NA4",
            |d| d.na4,
            t.map(|t| (t.na4_warn, t.na4_error)),
            (h.na4_proposed.warn, h.na4_proposed.error),
        ),
        with_legend_room(
            Chart::new(
                &format!(
                    "Sum of the sidebands n f_mesh +- k x {} Hz (n = 1..{}, k = 1..{}) over the fundamental",
                    study.shaft_frequency_hz, study.params.harmonics, study.params.sideband_orders
                ),
                "crack depth q0 [mm]",
                "sideband sum / f_mesh line [-]",
                vec![
                    Series {
                        label: "housing sensor".into(),
                        points: points(&|d| d.housing.sideband_sum / d.housing.harmonics[0]),
                    },
                    Series {
                        label: "gear body".into(),
                        points: points(&|d| d.gear_body.sideband_sum / d.gear_body.harmonics[0]),
                    },
                ],
            ),
            0.3,
        ),
    ];
    Figure {
        stem: "housing_indicator_trends",
        charts,
        width_px: 1400,
        height_px: 1800,
        tables: vec![housing_table(study, h)],
    }
}

/// `reproduction.csv`: one row per simulated depth ([`SUMMARY_COLUMNS`]).
pub fn summary_table(study: &Reproduction) -> Table {
    let rows = study.stiffness.len();
    let harmonic = |v: &[f64], n: usize| v.get(n).copied().unwrap_or(f64::NAN);
    let per_depth = |f: &dyn Fn(usize, &DepthStiffness, &DepthResponse) -> f64| -> Vec<f64> {
        (0..rows)
            .map(|i| f(i, &study.stiffness[i], &study.responses[i]))
            .collect()
    };
    let values: [Vec<f64>; 24] = [
        per_depth(&|_, s, _| s.depth_m * 1e3),
        per_depth(&|_, s, _| f64::from(u8::from(study.is_paper_depth(s.depth_m)))),
        per_depth(&|_, s, _| s.mean_mesh_n_per_m),
        per_depth(&|i, _, _| study.mesh_reduction_pct(i)),
        per_depth(&|_, s, _| s.cracked_pair_mean_n_per_m),
        per_depth(&|i, _, _| study.pair_reduction_pct(i)),
        per_depth(&|_, _, r| r.displacement.rms),
        per_depth(&|_, _, r| r.displacement.kurtosis),
        per_depth(&|_, _, r| r.accel.rms),
        per_depth(&|_, _, r| r.accel.kurtosis),
        per_depth(&|_, _, r| harmonic(&r.displacement.harmonics, 0)),
        per_depth(&|_, _, r| harmonic(&r.displacement.harmonics, 1)),
        per_depth(&|_, _, r| harmonic(&r.displacement.harmonics, 2)),
        per_depth(&|_, _, r| harmonic(&r.accel.harmonics, 0)),
        per_depth(&|_, _, r| harmonic(&r.accel.harmonics, 1)),
        per_depth(&|_, _, r| harmonic(&r.accel.harmonics, 2)),
        per_depth(&|_, _, r| r.displacement.first_sidebands[0]),
        per_depth(&|_, _, r| r.displacement.first_sidebands[1]),
        per_depth(&|_, _, r| r.accel.first_sidebands[0]),
        per_depth(&|_, _, r| r.accel.first_sidebands[1]),
        per_depth(&|_, _, r| r.displacement.sideband_sum),
        per_depth(&|_, _, r| r.accel.sideband_sum),
        per_depth(&|_, _, r| r.displacement.sideband_sum / harmonic(&r.displacement.harmonics, 0)),
        per_depth(&|_, _, r| r.accel.sideband_sum / harmonic(&r.accel.harmonics, 0)),
    ];
    Table {
        file_name: "reproduction.csv".into(),
        columns: SUMMARY_COLUMNS
            .iter()
            .zip(values)
            .enumerate()
            .map(|(i, (name, values))| {
                let format = match i {
                    0 => CellFormat::Depth,
                    1 => CellFormat::Integer,
                    _ => CellFormat::Scientific,
                };
                Column::new(*name, format, values)
            })
            .collect(),
    }
}

/// `reproduction.json`: the settings and the paper's claims, each with the criterion applied,
/// whether it holds and the numbers.
pub fn claims_document(study: &Reproduction, config: &GearboxConfig) -> serde_json::Value {
    let holding = study.claims.iter().filter(|c| c.holds).count();
    serde_json::json!({
        "paper": "Nguyen et al. 2025, Front. Mech. Eng. 11:1682102, Sections 3.1-3.2, Figures 7-14",
        "model": "corrected model of physics.md (potential energy + Sainsot fillet foundation, 6-DOF lumped model, fast integrator); Figures 7-14 on the seed's model (no housing, no band-limit states: point samples of the gear body), the housing study with the configured housing",
        "settings": {
            "paper_depths_mm": study.params.paper_depths_m.iter().map(|d| d * 1e3).collect::<Vec<_>>(),
            "all_depths_mm": study.depths_m().iter().map(|d| d * 1e3).collect::<Vec<_>>(),
            "spectrum_depth_mm": study.params.spectrum_depth_m * 1e3,
            "duration_s": study.params.duration_s,
            "settling_time_s": config.simulation.settling_time_s,
            "sample_rate_hz": config.simulation.sample_rate_hz,
            "integrator": config.simulation.integrator.as_str(),
            "mesh_frequency_hz": study.mesh_frequency_hz,
            "cracked_gear_frequency_hz": study.shaft_frequency_hz,
            "crack_gear": config.crack.gear.as_str(),
            "crack_tooth": config.crack.tooth,
            "crack_angle_deg": config.crack.angle_deg,
            "load_torque_nm": config.operating.load_torque_nm,
            "driver_speed_rpm": config.operating.driver_speed_rpm,
            "harmonics": study.params.harmonics,
            "sideband_orders": study.params.sideband_orders,
            "signals": "driver (pinion) y displacement [m] and y acceleration [m/s^2], y along the line of action",
        },
        "housing": study.housing.as_ref().map(|h| serde_json::json!({
            "signal": format!("{} sensor at the driver bearing, y axis (noise, ADC), seed {}; gear body: the driver's point-sampled y acceleration of the same run", h.sensor, config.sensors.seed),
            "windows_per_depth": h.params.windows,
            "window_revolutions": config.features.window_revolutions,
            "healthy_run": h.healthy,
            "node_thresholds": h.params.node_thresholds,
            "proposed_thresholds": { "fm4": h.fm4_proposed, "na4": h.na4_proposed },
        })),
        "claims_holding": holding,
        "claims_checked": study.claims.len(),
        "claims": study.claims,
    })
}

fn mm_label(depth_m: f64) -> String {
    format!("q0 = {} mm", format_number(depth_m * 1e3))
}

/// A depth in mm without float noise (0.30000000000000004 -> 0.3).
pub fn format_number(v: f64) -> String {
    let text = format!("{v:.6}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// An x value (angle, time, frequency) without float noise, to 1e-9.
fn format_abscissa(v: f64) -> String {
    let text = format!("{v:.9}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.to_owned()
    }
}

/// Widens the x range by `fraction` on the right: room for the legend (drawn lower right) so
/// that it hides no data.
fn with_legend_room(mut chart: Chart, fraction: f64) -> Chart {
    let (lo, hi) = chart.x_range.unwrap_or_else(|| {
        chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            })
    });
    if lo < hi {
        chart.x_range = Some((lo, hi + fraction * (hi - lo)));
    }
    chart
}

fn paper_indices(study: &Reproduction) -> Vec<usize> {
    (0..study.stiffness.len())
        .filter(|&i| study.is_paper_depth(study.stiffness[i].depth_m))
        .collect()
}

fn depth_column(prefix: &str, depth_m: f64, unit: &str) -> String {
    format!("{prefix}_q{}mm_{unit}", format_number(depth_m * 1e3))
}

fn crack_text(config: &GearboxConfig) -> String {
    let crack = &config.crack;
    format!(
        "crack on tooth {} of the {} gear, {} deg, through the face width",
        crack.tooth,
        crack.gear.as_str(),
        crack.angle_deg
    )
}

/// A stiffness curve of depth `i` in 1e8 N/m.
fn stiffness_series(study: &Reproduction, points: &[(f64, f64)], i: usize) -> Series {
    Series {
        label: mm_label(study.stiffness[i].depth_m),
        points: points.iter().map(|&(a, k)| (a, k / 1e8)).collect(),
    }
}

/// The curve `pick` of every paper depth against the driver angle.
fn curve_table(
    study: &Reproduction,
    paper: &[usize],
    file_name: &str,
    pick: fn(&DepthStiffness) -> &Vec<(f64, f64)>,
) -> Table {
    let x = pick(&study.stiffness[paper[0]])
        .iter()
        .map(|p| p.0)
        .collect();
    let mut columns = vec![Column::new("driver_angle_deg", CellFormat::Abscissa, x)];
    columns.extend(paper.iter().map(|&i| {
        let s = &study.stiffness[i];
        Column::new(
            depth_column("k", s.depth_m, "n_per_m"),
            CellFormat::Scientific,
            pick(s).iter().map(|p| p.1).collect(),
        )
    }));
    Table {
        file_name: file_name.into(),
        columns,
    }
}

/// Figure 7: mesh stiffness, one revolution and the cracked pair's passage.
fn fig07_mesh_stiffness(study: &Reproduction, config: &GearboxConfig, paper: &[usize]) -> Figure {
    let crack_text = crack_text(config);
    let revolution_chart = Chart::new(
        &format!("Fig. 7a: mesh stiffness over one revolution of the cracked gear ({crack_text})"),
        "driver angle since the cracked tooth's pair enters contact [deg]",
        "mesh stiffness k_m [1e8 N/m]",
        paper
            .iter()
            .map(|&i| stiffness_series(study, &study.stiffness[i].revolution, i))
            .collect(),
    );
    let passage_chart = Chart::new(
        &format!(
            "Fig. 7b: zoom on the cracked pair's passage (in contact from 0 to {:.2} deg)",
            study.pair_contact_deg
        ),
        "driver angle since the cracked tooth's pair enters contact [deg]",
        "mesh stiffness k_m [1e8 N/m]",
        paper
            .iter()
            .map(|&i| stiffness_series(study, &study.stiffness[i].passage, i))
            .collect(),
    );
    Figure {
        stem: "fig07_mesh_stiffness",
        charts: vec![revolution_chart, passage_chart],
        width_px: 1400,
        height_px: 1100,
        tables: vec![
            curve_table(study, paper, "fig07_mesh_stiffness.csv", |s| &s.revolution),
            curve_table(study, paper, "fig07_mesh_stiffness_passage.csv", |s| {
                &s.passage
            }),
        ],
    }
}

/// Figure 8: the cracked pair alone.
fn fig08_cracked_pair_stiffness(
    study: &Reproduction,
    config: &GearboxConfig,
    paper: &[usize],
) -> Figure {
    let pair_chart = Chart::new(
        &format!(
            "Fig. 8: stiffness of the cracked tooth's pair over its contact ({})",
            crack_text(config)
        ),
        "driver angle since the cracked tooth's pair enters contact [deg]",
        "pair stiffness k_pair [1e8 N/m]",
        paper
            .iter()
            .map(|&i| stiffness_series(study, &study.stiffness[i].cracked_pair, i))
            .collect(),
    );
    Figure {
        stem: "fig08_cracked_pair_stiffness",
        charts: vec![pair_chart],
        width_px: 1400,
        height_px: 650,
        tables: vec![curve_table(
            study,
            paper,
            "fig08_cracked_pair_stiffness.csv",
            |s| &s.cracked_pair,
        )],
    }
}

/// Figure 9: mean stiffness reduction against depth.
fn fig09_mean_stiffness_reduction(study: &Reproduction, config: &GearboxConfig) -> Figure {
    let depths_mm: Vec<f64> = study.depths_m().iter().map(|d| d * 1e3).collect();
    let all = 0..study.stiffness.len();
    let charts = vec![
        Chart::new(
            "Fig. 9: reduction of the cracked pair's mean stiffness over its meshing period (its contact), against the healthy pair",
            "crack depth q0 [mm]",
            "mean stiffness reduction [%]",
            vec![Series {
                label: String::new(),
                points: all
                    .clone()
                    .map(|i| (depths_mm[i], study.pair_reduction_pct(i)))
                    .collect(),
            }],
        ),
        Chart::new(
            &format!(
                "reduction of the mesh's mean stiffness over one revolution of the cracked gear (one pair in {} has the cracked tooth)",
                config.gears.teeth(config.crack.gear)
            ),
            "crack depth q0 [mm]",
            "mean stiffness reduction [%]",
            vec![Series {
                label: String::new(),
                points: all
                    .clone()
                    .map(|i| (depths_mm[i], study.mesh_reduction_pct(i)))
                    .collect(),
            }],
        ),
    ];
    let per_depth = |f: &dyn Fn(usize) -> f64| all.clone().map(f).collect::<Vec<_>>();
    let table = Table {
        file_name: "fig09_mean_stiffness_reduction.csv".into(),
        columns: vec![
            Column::new("depth_mm", CellFormat::Depth, depths_mm.clone()),
            Column::new(
                "cracked_pair_mean_n_per_m",
                CellFormat::Scientific,
                per_depth(&|i| study.stiffness[i].cracked_pair_mean_n_per_m),
            ),
            Column::new(
                "cracked_pair_mean_reduction_pct",
                CellFormat::Scientific,
                per_depth(&|i| study.pair_reduction_pct(i)),
            ),
            Column::new(
                "mesh_mean_n_per_m",
                CellFormat::Scientific,
                per_depth(&|i| study.stiffness[i].mean_mesh_n_per_m),
            ),
            Column::new(
                "mesh_mean_reduction_pct",
                CellFormat::Scientific,
                per_depth(&|i| study.mesh_reduction_pct(i)),
            ),
        ],
    };
    Figure {
        stem: "fig09_mean_stiffness_reduction",
        charts,
        width_px: 1400,
        height_px: 1000,
        tables: vec![table],
    }
}

/// Figure 10: driver y displacement over the paper's 0.2-0.3 s.
fn fig10_driver_y_displacement(
    study: &Reproduction,
    config: &GearboxConfig,
    paper: &[usize],
) -> Figure {
    let fs = study.responses[0].sample_rate_hz;
    let settling = config.simulation.settling_time_s;
    let window = ((study.params.time_window_s * fs).round() as usize)
        .min(study.responses[0].displacement_y_m.len());
    let time: Vec<f64> = (0..window).map(|n| settling + n as f64 / fs).collect();
    let x_label = format!("simulated time [s] (0-{settling} s: settling, not shown)");
    // One y range for all depths, so that the panels compare.
    let (y_lo, y_hi) = paper
        .iter()
        .flat_map(|&i| study.responses[i].displacement_y_m[..window].iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
            (a.min(y * 1e6), b.max(y * 1e6))
        });
    let y_margin = 0.05 * (y_hi - y_lo);
    let healthy = study.index_of(0.0);
    let mut charts: Vec<Chart> = paper
        .iter()
        .map(|&i| {
            let r = &study.responses[i];
            let mut chart = Chart::new(
                &format!("Fig. 10: driver y displacement, {}", mm_label(r.depth_m)),
                &x_label,
                "y_p [um]",
                vec![Series {
                    label: String::new(),
                    points: time
                        .iter()
                        .zip(&r.displacement_y_m)
                        .map(|(&t, &y)| (t, y * 1e6))
                        .collect(),
                }],
            );
            chart.y_range = Some((y_lo - y_margin, y_hi + y_margin));
            chart
        })
        .collect();
    let residual_chart = Chart::new(
        &format!(
            "change against the healthy pair y_p(q0) - y_p(0): one impulse per revolution of the cracked gear ({:.4} s)",
            1.0 / study.shaft_frequency_hz
        ),
        &x_label,
        "y_p(q0) - y_p(0) [um]",
        // Deepest first, so that the smaller changes are drawn over it and stay visible.
        paper
            .iter()
            .rev()
            .filter(|&&i| i != healthy)
            .map(|&i| Series {
                label: mm_label(study.responses[i].depth_m),
                points: time
                    .iter()
                    .zip(&study.responses[i].displacement_y_m)
                    .zip(&study.responses[healthy].displacement_y_m)
                    .map(|((&t, &y), &y0)| (t, (y - y0) * 1e6))
                    .collect(),
            })
            .collect(),
    );
    charts.push(with_legend_room(residual_chart, 0.12));
    let height_px = 260 * charts.len() as u32;
    let mut columns = vec![Column::new(
        "simulated_time_s",
        CellFormat::Abscissa,
        time.clone(),
    )];
    columns.extend(paper.iter().map(|&i| {
        let r = &study.responses[i];
        Column::new(
            depth_column("y", r.depth_m, "m"),
            CellFormat::Scientific,
            r.displacement_y_m[..window].to_vec(),
        )
    }));
    Figure {
        stem: "fig10_driver_y_displacement",
        charts,
        width_px: 1400,
        height_px,
        tables: vec![Table {
            file_name: "fig10_driver_y_displacement.csv".into(),
            columns,
        }],
    }
}

/// The points of spectrum `s` (scaled by `scale`) from `lo` to `hi` Hz, without the DC bin.
fn spectrum_series(s: &AmplitudeSpectrum, scale: f64, lo: f64, hi: f64, label: String) -> Series {
    Series {
        label,
        points: (1..s.amplitudes.len())
            .map(|k| (s.frequency_hz(k), s.amplitudes[k] * scale))
            .filter(|p| p.0 >= lo && p.0 <= hi)
            .collect(),
    }
}

/// A spectrum chart: logarithmic amplitudes over six decades below the highest line (the rest
/// is the rounding floor).
fn log_chart(title: String, y_label: &str, series: Vec<Series>, x: (f64, f64)) -> Chart {
    let mut chart = Chart::new(&title, "frequency [Hz]", y_label, series);
    chart.log_y = true;
    chart.x_range = Some(x);
    let peak = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(0.0, f64::max);
    if peak > 0.0 {
        chart.y_range = Some((peak * 1e-6, peak * 2.0));
    }
    chart
}

/// Figures 11-12: spectra of the healthy pair and of the spectrum depth.
fn fig11_12_spectra(study: &Reproduction) -> Figure {
    let healthy = study.index_of(0.0);
    let cracked = study.index_of(study.params.spectrum_depth_m);
    let (h, c) = (&study.responses[healthy], &study.responses[cracked]);
    let f_max_hz = h.sample_rate_hz / 2.0;
    let record = format!(
        "2|X|/N, rectangular window of {} s = {} revolutions, {} Hz bins",
        study.params.duration_s,
        (study.params.duration_s * study.shaft_frequency_hz).round(),
        h.displacement_spectrum.bin_width_hz
    );
    let both = [
        (h, "Fig. 11", "healthy, q0 = 0 mm".to_owned()),
        (c, "Fig. 12", mm_label(c.depth_m)),
    ];
    let mut charts = Vec::new();
    for (r, fig, label) in &both {
        charts.push(log_chart(
            if *fig == "Fig. 11" {
                format!("{fig}: spectrum of the driver y displacement, {label} ({record})")
            } else {
                format!("{fig}: spectrum of the driver y displacement, {label}")
            },
            "amplitude of y_p [um]",
            vec![spectrum_series(
                &r.displacement_spectrum,
                1e6,
                0.0,
                f_max_hz,
                String::new(),
            )],
            (0.0, 1.02 * f_max_hz),
        ));
    }
    for (r, fig, label) in &both {
        charts.push(log_chart(
            format!("{fig} (acceleration): spectrum of the driver y acceleration, {label}"),
            "amplitude of a_y [m/s^2]",
            vec![spectrum_series(
                &r.accel_spectrum,
                1.0,
                0.0,
                f_max_hz,
                String::new(),
            )],
            (0.0, 1.02 * f_max_hz),
        ));
    }
    let frequencies: Vec<f64> = (0..h.displacement_spectrum.amplitudes.len())
        .map(|k| h.displacement_spectrum.frequency_hz(k))
        .collect();
    let table = Table {
        file_name: "fig11_12_spectra.csv".into(),
        columns: vec![
            Column::new("frequency_hz", CellFormat::Abscissa, frequencies),
            Column::new(
                depth_column("disp_amplitude", 0.0, "m"),
                CellFormat::Scientific,
                h.displacement_spectrum.amplitudes.clone(),
            ),
            Column::new(
                depth_column("disp_amplitude", c.depth_m, "m"),
                CellFormat::Scientific,
                c.displacement_spectrum.amplitudes.clone(),
            ),
            Column::new(
                depth_column("accel_amplitude", 0.0, "mps2"),
                CellFormat::Scientific,
                h.accel_spectrum.amplitudes.clone(),
            ),
            Column::new(
                depth_column("accel_amplitude", c.depth_m, "mps2"),
                CellFormat::Scientific,
                c.accel_spectrum.amplitudes.clone(),
            ),
        ],
    };
    Figure {
        stem: "fig11_12_spectra",
        charts,
        width_px: 1400,
        height_px: 1500,
        tables: vec![table],
    }
}

/// Figure 13: zoom on the sidebands around each mesh harmonic.
fn fig13_sideband_zoom(study: &Reproduction) -> Figure {
    let h = &study.responses[study.index_of(0.0)];
    let c = &study.responses[study.index_of(study.params.spectrum_depth_m)];
    let span_hz = (study.params.sideband_orders as f64 + 3.0) * study.shaft_frequency_hz;
    let mut charts = Vec::new();
    for (signal, unit, scale) in [
        ("displacement", "y_p [um]", 1e6),
        ("acceleration", "a_y [m/s^2]", 1.0),
    ] {
        let pick = |r: &DepthResponse| {
            if signal == "displacement" {
                r.displacement_spectrum.clone()
            } else {
                r.accel_spectrum.clone()
            }
        };
        for n in 1..=study.params.harmonics {
            let centre = n as f64 * study.mesh_frequency_hz;
            let (lo, hi) = (centre - span_hz, centre + span_hz);
            let chart = log_chart(
                format!(
                    "Fig. 13: driver y {signal} around {n} x f_mesh = {centre} Hz: sidebands at {centre} +- k x {} Hz",
                    study.shaft_frequency_hz
                ),
                &format!("amplitude of {unit}"),
                vec![
                    spectrum_series(&pick(c), scale, lo, hi, mm_label(c.depth_m)),
                    spectrum_series(&pick(h), scale, lo, hi, "healthy, q0 = 0 mm".into()),
                ],
                (lo, hi),
            );
            charts.push(with_legend_room(chart, 0.2));
        }
    }
    let height_px = 300 * charts.len() as u32;
    Figure {
        stem: "fig13_sideband_zoom",
        charts,
        width_px: 1400,
        height_px,
        tables: Vec::new(),
    }
}

/// Figure 14: RMS and kurtosis against depth, with the line and quadratic fits.
fn fig14_rms_kurtosis(study: &Reproduction) -> Figure {
    let depths_mm: Vec<f64> = study.depths_m().iter().map(|d| d * 1e3).collect();
    let indicator = |f: &dyn Fn(&DepthResponse) -> f64, scale: f64| -> Vec<(f64, f64)> {
        study
            .responses
            .iter()
            .zip(&depths_mm)
            .map(|(r, &d)| (d, f(r) * scale))
            .collect()
    };
    let with_fits = |title: &str, y_label: &str, points: Vec<(f64, f64)>| {
        let x: Vec<f64> = points.iter().map(|p| p.0).collect();
        let y: Vec<f64> = points.iter().map(|p| p.1).collect();
        let mut series = vec![Series {
            label: "model".into(),
            points,
        }];
        let dense = grid(0.0, x.iter().copied().fold(0.0, f64::max), 0.01, true);
        for (degree, name) in [(1, "line"), (2, "quadratic")] {
            if let Some(fit) = PolynomialFit::fit(&x, &y, degree) {
                series.push(Series {
                    label: format!("least-squares {name}, R^2 = {:.4}", fit.r_squared),
                    points: dense.iter().map(|&q| (q, fit.value_at(q))).collect(),
                });
            }
        }
        with_legend_room(
            Chart::new(title, "crack depth q0 [mm]", y_label, series),
            0.35,
        )
    };
    let charts = vec![
        with_fits(
            "Fig. 14: RMS of the driver y displacement",
            "RMS of y_p [um]",
            indicator(&|r| r.displacement.rms, 1e6),
        ),
        with_fits(
            "Fig. 14: kurtosis of the driver y displacement",
            "kurtosis of y_p [-]",
            indicator(&|r| r.displacement.kurtosis, 1.0),
        ),
        with_fits(
            "Fig. 14 (acceleration): RMS of the driver y acceleration",
            "RMS of a_y [m/s^2]",
            indicator(&|r| r.accel.rms, 1.0),
        ),
        with_fits(
            "Fig. 14 (acceleration): kurtosis of the driver y acceleration",
            "kurtosis of a_y [-]",
            indicator(&|r| r.accel.kurtosis, 1.0),
        ),
    ];
    Figure {
        stem: "fig14_rms_kurtosis",
        charts,
        width_px: 1400,
        height_px: 1500,
        tables: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_write_their_formats() {
        let table = Table {
            file_name: "t.csv".into(),
            columns: vec![
                Column::new("x", CellFormat::Abscissa, vec![0.1 + 0.2, -0.0]),
                Column::new("q", CellFormat::Depth, vec![0.30000000000000004, 1.0]),
                Column::new("flag", CellFormat::Integer, vec![1.0, 0.0]),
                Column::new("v", CellFormat::Scientific, vec![1234.5, f64::NAN]),
            ],
        };
        let mut out = Vec::new();
        table.write_csv(&mut out).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "x,q,flag,v\n0.3,0.3,1,1.2345e3\n0,1,0,NaN\n"
        );
    }
}
