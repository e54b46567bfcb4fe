//! Figures per fault (issue 15, docs/design/faults.md "Figures"): for each fault type (crack,
//! spall, pitting, chip, missing tooth, eccentricity) at the configured operating point, the mesh
//! stiffness over one revolution vs healthy and the housing accelerometer's spectrum around the
//! mesh frequency vs healthy.
//!
//! Pure, like [`super::housing`]: each case is the configuration with one fault set (on driven
//! tooth 0, or the driven gear's run-out), run on the engine with the housing on and the driver
//! sensor at the driver bearing ([`super::housing::housing_config_at`]): its y axis, noise and
//! ADC included, and beside it the housing's noise-free acceleration there (the model's point
//! samples). The noise-free faulty minus healthy record is the fault's own response, whose
//! kurtosis and RMS say whether it is an impulse and how large it is. The record spans whole revolutions of both gears (lcm(z1, z2)
//! mesh cycles, 0.15 s at the defaults), so every shaft-rate sideband falls on a bin.

use serde::Serialize;

use super::figures::{CellFormat, Column, Figure, Table};
use super::housing::housing_config_at;
use super::plot::{Chart, Series};
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::stiffness_table::revolution_table;
use gearbox_sim_core::physics::{GearSide, MeshStiffness, PhysicsError, Quadrature, ToothCrack};
use gearbox_sim_core::signal::SignalError;
use gearbox_sim_core::signal::spectrum::{SpectralWindow, SpectrumAnalyzer};
use gearbox_sim_core::sim::{Block, Gearbox, ModelOutputs};

/// Settings of the fault figures.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultFigureParams {
    /// Analysed record, s, rounded to whole revolutions of both gears (default: 1.2, eight
    /// times 0.15 s at the defaults: 0.83 Hz bins).
    pub duration_s: f64,
    /// Half width of the spectrum's band around the mesh frequency, Hz (default: 300).
    pub band_hz: f64,
    /// Driver-angle step of the stiffness curves, deg (default: 0.1).
    pub stiffness_step_deg: f64,
    /// Worker threads (0: one per core; results do not depend on it) (default: 0).
    pub threads: usize,
}

impl Default for FaultFigureParams {
    fn default() -> Self {
        Self {
            duration_s: 1.2,
            band_hz: 300.0,
            stiffness_step_deg: 0.1,
            threads: 0,
        }
    }
}

/// Errors of the fault figures.
#[derive(Debug, thiserror::Error)]
pub enum FaultStudyError {
    /// A setting is out of range.
    #[error("{field} = {value}: {reason}")]
    Invalid {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// The physics rejected a case's configuration.
    #[error("fault case {case}: {source}")]
    Physics {
        /// The case.
        case: &'static str,
        /// Why.
        #[source]
        source: PhysicsError,
    },
    /// The engine failed on a case.
    #[error("fault case {case}: {message}")]
    Engine {
        /// The case.
        case: &'static str,
        /// The engine's error, formatted.
        message: String,
    },
    /// A spectrum could not be computed.
    #[error("fault case {case}: {source}")]
    Signal {
        /// The case.
        case: &'static str,
        /// Why.
        #[source]
        source: SignalError,
    },
}

/// One fault case: its name (the file stem's tail), what it is, and the setting that makes it.
#[derive(Debug, Clone)]
pub struct FaultCase {
    /// `crack`, `spall`, `pitting`, `chip`, `missing_tooth` or `eccentricity`.
    pub name: &'static str,
    /// What is set, for titles and docs (e.g. "spall 0.2 mm deep, 10 mm wide").
    pub description: &'static str,
    /// The `--set` parameters that give it (for the docs).
    pub parameters: &'static str,
    /// The configuration with the fault.
    pub config: GearboxConfig,
}

/// The cases on `config` (its other settings kept, its own faults cleared first): the severities
/// of docs/design/faults.md's figures, each on driven tooth 0.
pub fn fault_cases(config: &GearboxConfig) -> Vec<FaultCase> {
    let mut healthy = config.clone();
    healthy.crack.depth_m = 0.0;
    healthy.crack.second_depth_m = 0.0;
    healthy.faults = Default::default();
    let case = |name, description, parameters, set: &dyn Fn(&mut GearboxConfig)| {
        let mut c = healthy.clone();
        set(&mut c);
        FaultCase {
            name,
            description,
            parameters,
            config: c,
        }
    };
    vec![
        case(
            "crack",
            "root crack 1.2 mm deep at 60 deg",
            "crack_depth_m=0.0012",
            &|c| c.crack.depth_m = 1.2e-3,
        ),
        case(
            "spall",
            "spall 0.2 mm deep, 10 mm of the face, 1 mm long at the pitch circle",
            "spall.depth_m=0.0002 spall.width_m=0.01",
            &|c| {
                c.faults.spall.depth_m = 0.2e-3;
                c.faults.spall.width_m = 10e-3;
            },
        ),
        case(
            "pitting",
            "40 pits, 0.2-0.5 mm radius, 0.1 mm deep, within 1 mm of the pitch circle",
            "pitting.count=40",
            &|c| c.faults.pitting.count = 40,
        ),
        case(
            "chip",
            "tip broken off across the face over 1 mm",
            "chip.length_m=0.001 chip.width_m=0.02",
            &|c| {
                c.faults.chip.length_m = 1e-3;
                c.faults.chip.width_m = 20e-3;
            },
        ),
        case(
            "missing_tooth",
            "missing tooth",
            "missing_tooth.tooth=0",
            &|c| c.faults.missing_tooth.tooth = 0,
        ),
        case(
            "eccentricity",
            "run-out of the driven gear, 20 um",
            "eccentricity.driven_m=2e-5",
            &|c| c.faults.eccentricity.driven_m = 20e-6,
        ),
    ]
}

/// What one case gave, with the healthy reference's numbers beside it.
#[derive(Debug, Clone, Serialize)]
pub struct FaultSignature {
    /// The case's name.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Its parameters.
    pub parameters: &'static str,
    /// Driver angle of the stiffness rows, deg from the reference pair's entry.
    #[serde(skip)]
    pub angle_deg: Vec<f64>,
    /// Mesh stiffness with the fault, N/m.
    #[serde(skip)]
    pub stiffness_n_per_m: Vec<f64>,
    /// Healthy mesh stiffness, N/m.
    #[serde(skip)]
    pub healthy_stiffness_n_per_m: Vec<f64>,
    /// The eccentricity's transmission error at the rows, m (0 for the tooth faults).
    #[serde(skip)]
    pub transmission_error_m: Vec<f64>,
    /// Frequencies of the spectrum band, Hz.
    #[serde(skip)]
    pub frequency_hz: Vec<f64>,
    /// Spectrum with the fault, m/s^2.
    #[serde(skip)]
    pub spectrum_mps2: Vec<f64>,
    /// Healthy spectrum, m/s^2.
    #[serde(skip)]
    pub healthy_spectrum_mps2: Vec<f64>,
    /// Frequencies of the noise-free spectrum band, Hz.
    #[serde(skip)]
    pub model_frequency_hz: Vec<f64>,
    /// Noise-free housing spectrum with the fault, m/s^2.
    #[serde(skip)]
    pub model_spectrum_mps2: Vec<f64>,
    /// Noise-free healthy housing spectrum, m/s^2.
    #[serde(skip)]
    pub healthy_model_spectrum_mps2: Vec<f64>,
    /// Largest relative stiffness loss over the revolution, 1 - k / k_healthy.
    pub max_stiffness_loss: f64,
    /// Mesh line (first harmonic) with the fault, m/s^2.
    pub mesh_line_mps2: f64,
    /// Sum of the sidebands f_mesh +- 1..3 driven-shaft orders with the fault, m/s^2.
    pub driven_sidebands_mps2: f64,
    /// The same, healthy (the noise floor and the mesh's own content), m/s^2.
    pub healthy_driven_sidebands_mps2: f64,
    /// Sum of the sidebands f_mesh +- 1..3 driver-shaft orders with the fault, m/s^2.
    pub driver_sidebands_mps2: f64,
    /// The same, healthy, m/s^2.
    pub healthy_driver_sidebands_mps2: f64,
    /// Noise-free: mesh line with the fault, m/s^2.
    pub model_mesh_line_mps2: f64,
    /// Noise-free: driven-shaft sidebands (+-1..3) with the fault, m/s^2.
    pub model_driven_sidebands_mps2: f64,
    /// Noise-free: the same, healthy, m/s^2.
    pub healthy_model_driven_sidebands_mps2: f64,
    /// Noise-free: driver-shaft sidebands (+-1..3) with the fault, m/s^2.
    pub model_driver_sidebands_mps2: f64,
    /// Noise-free: the same, healthy, m/s^2.
    pub healthy_model_driver_sidebands_mps2: f64,
    /// RMS of the fault's own response (noise-free faulty minus healthy record), m/s^2.
    pub added_rms_mps2: f64,
    /// Kurtosis of that response (3 for Gaussian noise, below 3 for a smooth modulation, high
    /// for an impulse per revolution).
    pub added_kurtosis: f64,
}

/// The whole study: the cases in [`fault_cases`] order.
#[derive(Debug, Clone, Serialize)]
pub struct FaultStudy {
    /// Mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Driver shaft rate, Hz.
    pub driver_shaft_hz: f64,
    /// Driven shaft rate, Hz.
    pub driven_shaft_hz: f64,
    /// Analysed record, s.
    pub duration_s: f64,
    /// Sensor rate, Hz.
    pub sensor_rate_hz: f64,
    /// Model (noise-free record) rate, Hz.
    pub model_rate_hz: f64,
    /// The cases.
    pub cases: Vec<FaultSignature>,
}

/// What one run gave: the driver sensor's y and the housing's noise-free y at the driver
/// bearing (model samples).
struct Record {
    sensor_y: Vec<f64>,
    model_y: Vec<f64>,
}

/// The records of `duration_s` of `config` (housing on, at the driver bearing).
fn sensor_record(
    config: &GearboxConfig,
    duration_s: f64,
    case: &'static str,
) -> Result<Record, FaultStudyError> {
    let at = housing_config_at(config, config.crack.depth_m);
    let err = |e: gearbox_sim_core::sim::SimError| FaultStudyError::Engine {
        case,
        message: e.to_string(),
    };
    let mut gearbox =
        Gearbox::with_outputs(&at, at.constant_inputs(), ModelOutputs::GroundTruth).map_err(err)?;
    let rate_hz =
        gearbox
            .sensor_rate_hz(GearSide::Driver)
            .ok_or_else(|| FaultStudyError::Engine {
                case,
                message: "the driver sensor is not fitted".into(),
            })?;
    let samples = (duration_s * rate_hz).round() as usize;
    let model_samples = (duration_s * gearbox.model_rate_hz()).round() as usize;
    let chunk = (gearbox.model_rate_hz() * 0.05).round() as usize;
    let mut record = Record {
        sensor_y: Vec::with_capacity(samples),
        model_y: Vec::with_capacity(model_samples),
    };
    let mut block = Block::default();
    while record.sensor_y.len() < samples || record.model_y.len() < model_samples {
        block.clear();
        gearbox.advance(chunk, &mut block).map_err(err)?;
        record.sensor_y.extend(
            block.sensors[GearSide::Driver.index()]
                .iter()
                .map(|s| s.accel_mps2[1]),
        );
        record
            .model_y
            .extend(block.model.iter().map(|m| m.housing_point_accel_mps2[0][1]));
    }
    record.sensor_y.truncate(samples);
    record.model_y.truncate(model_samples);
    Ok(record)
}

/// Mesh stiffness over one period of `config`'s faults (and the healthy pair's), and the
/// driven-gear eccentricity's transmission error at the same angles.
type StiffnessCurves = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn stiffness_curves(
    config: &GearboxConfig,
    step_deg: f64,
    case: &'static str,
) -> Result<StiffnessCurves, FaultStudyError> {
    let physics = |source| FaultStudyError::Physics { case, source };
    let cracks = config.crack.to_cracks();
    let mut engine = MeshStiffness::new(
        &config.gears,
        &config.material,
        &cracks,
        Quadrature::default(),
    )
    .map_err(physics)?;
    engine
        .set_faults(&config.faults.to_faults())
        .map_err(physics)?;
    let healthy_cracks: Vec<ToothCrack> = cracks
        .iter()
        .map(|c| ToothCrack {
            depth_profile_m: vec![0.0],
            ..c.clone()
        })
        .collect();
    let healthy = MeshStiffness::new(
        &config.gears,
        &config.material,
        &healthy_cracks,
        Quadrature::default(),
    )
    .map_err(physics)?;
    let table = revolution_table(&engine, &healthy, step_deg);
    let (z1, z2) = (
        f64::from(config.gears.driver_teeth),
        f64::from(config.gears.driven_teeth),
    );
    let start_rad = engine.reference_pair_index() as f64 * std::f64::consts::TAU / z1;
    let e = &config.faults.eccentricity;
    Ok((
        table.rows.iter().map(|r| r.driver_angle_deg).collect(),
        table.rows.iter().map(|r| r.k_mesh_n_per_m).collect(),
        table
            .rows
            .iter()
            .map(|r| r.k_mesh_healthy_n_per_m)
            .collect(),
        table
            .rows
            .iter()
            .map(|r| {
                e.at(start_rad + r.driver_angle_deg.to_radians(), z1 / z2)
                    .error_m
            })
            .collect(),
    ))
}

fn kurtosis(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let m2 = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let m4 = x.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n;
    if m2 > 0.0 { m4 / (m2 * m2) } else { 0.0 }
}

/// Runs every case of [`fault_cases`] on `config` and the healthy reference.
pub fn fault_study(
    config: &GearboxConfig,
    params: &FaultFigureParams,
) -> Result<FaultStudy, FaultStudyError> {
    for (field, value, ok, reason) in [
        (
            "duration_s",
            params.duration_s,
            params.duration_s > 0.0 && params.duration_s <= 60.0,
            "must be in (0, 60] s",
        ),
        (
            "band_hz",
            params.band_hz,
            params.band_hz > 0.0,
            "must be positive",
        ),
        (
            "stiffness_step_deg",
            params.stiffness_step_deg,
            params.stiffness_step_deg > 0.0 && params.stiffness_step_deg <= 1.0,
            "must be in (0, 1] deg",
        ),
    ] {
        if !(value.is_finite() && ok) {
            return Err(FaultStudyError::Invalid {
                field,
                value,
                reason,
            });
        }
    }
    let cases = fault_cases(config);
    let gears = &config.gears;
    let mesh_hz = config.operating.mesh_frequency_hz(gears);
    let (z1, z2) = (gears.driver_teeth, gears.driven_teeth);
    let driver_hz = mesh_hz / f64::from(z1);
    let driven_hz = mesh_hz / f64::from(z2);
    let common_period_s = (num_lcm(u64::from(z1), u64::from(z2)) as f64) / mesh_hz;
    let periods = (params.duration_s / common_period_s).round().max(1.0);
    let duration_s = periods * common_period_s;
    // Probe the sensor rate once (the healthy case's engine).
    let healthy_config = {
        let mut c = cases[0].config.clone();
        c.crack.depth_m = 0.0;
        c
    };
    let probe = Gearbox::with_outputs(
        &housing_config_at(&healthy_config, 0.0),
        healthy_config.constant_inputs(),
        ModelOutputs::GroundTruth,
    )
    .map_err(|e| FaultStudyError::Engine {
        case: "healthy",
        message: e.to_string(),
    })?;
    let rate_hz = probe.sensor_rate_hz(GearSide::Driver).unwrap_or(0.0);
    let model_rate_hz = probe.model_rate_hz();
    // Index 0 is the healthy reference, then the cases.
    let records = gearbox_sim_core::parallel::try_map(
        cases.len() + 1,
        gearbox_sim_core::parallel::worker_count(params.threads),
        |i| {
            if i == 0 {
                sensor_record(&healthy_config, duration_s, "healthy")
            } else {
                sensor_record(&cases[i - 1].config, duration_s, cases[i - 1].name)
            }
        },
    )?;
    let mut analyzer = SpectrumAnalyzer::new();
    let spectrum = |analyzer: &mut SpectrumAnalyzer, x: &[f64], rate: f64, case: &'static str| {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
        analyzer
            .amplitude_spectrum(&centred, rate, SpectralWindow::Rectangular)
            .map_err(|source| FaultStudyError::Signal { case, source })
    };
    let healthy_spectrum = spectrum(&mut analyzer, &records[0].sensor_y, rate_hz, "healthy")?;
    let healthy_model = spectrum(&mut analyzer, &records[0].model_y, model_rate_hz, "healthy")?;
    let sidebands = |s: &gearbox_sim_core::signal::AmplitudeSpectrum, shaft_hz: f64, case| {
        s.sideband_amplitudes(mesh_hz, shaft_hz, 1, 3)
            .map(|v| v.iter().sum::<f64>())
            .map_err(|source| FaultStudyError::Signal { case, source })
    };
    let band_of = |s: &gearbox_sim_core::signal::AmplitudeSpectrum| -> Vec<usize> {
        (0..s.amplitudes.len())
            .filter(|&k| (s.frequency_hz(k) - mesh_hz).abs() <= params.band_hz)
            .collect()
    };
    let band = band_of(&healthy_spectrum);
    let model_band = band_of(&healthy_model);
    let mut signatures = Vec::new();
    for (case, record) in cases.iter().zip(&records[1..]) {
        let s = spectrum(&mut analyzer, &record.sensor_y, rate_hz, case.name)?;
        let m = spectrum(&mut analyzer, &record.model_y, model_rate_hz, case.name)?;
        let (angle, k, k0, e) =
            stiffness_curves(&case.config, params.stiffness_step_deg, case.name)?;
        let added: Vec<f64> = record
            .model_y
            .iter()
            .zip(&records[0].model_y)
            .map(|(a, b)| a - b)
            .collect();
        let added_rms = (added.iter().map(|v| v * v).sum::<f64>() / added.len() as f64).sqrt();
        signatures.push(FaultSignature {
            name: case.name,
            description: case.description,
            parameters: case.parameters,
            max_stiffness_loss: k
                .iter()
                .zip(&k0)
                .map(|(k, k0)| 1.0 - k / k0)
                .fold(0.0, f64::max),
            angle_deg: angle,
            stiffness_n_per_m: k,
            healthy_stiffness_n_per_m: k0,
            transmission_error_m: e,
            frequency_hz: band.iter().map(|&b| s.frequency_hz(b)).collect(),
            spectrum_mps2: band.iter().map(|&b| s.amplitudes[b]).collect(),
            healthy_spectrum_mps2: band
                .iter()
                .map(|&b| healthy_spectrum.amplitudes[b])
                .collect(),
            model_frequency_hz: model_band.iter().map(|&b| m.frequency_hz(b)).collect(),
            model_spectrum_mps2: model_band.iter().map(|&b| m.amplitudes[b]).collect(),
            healthy_model_spectrum_mps2: model_band
                .iter()
                .map(|&b| healthy_model.amplitudes[b])
                .collect(),
            model_mesh_line_mps2: m.amplitude_at(mesh_hz).map_err(|source| {
                FaultStudyError::Signal {
                    case: case.name,
                    source,
                }
            })?,
            model_driven_sidebands_mps2: sidebands(&m, driven_hz, case.name)?,
            healthy_model_driven_sidebands_mps2: sidebands(&healthy_model, driven_hz, case.name)?,
            model_driver_sidebands_mps2: sidebands(&m, driver_hz, case.name)?,
            healthy_model_driver_sidebands_mps2: sidebands(&healthy_model, driver_hz, case.name)?,
            mesh_line_mps2: s
                .amplitude_at(mesh_hz)
                .map_err(|source| FaultStudyError::Signal {
                    case: case.name,
                    source,
                })?,
            driven_sidebands_mps2: sidebands(&s, driven_hz, case.name)?,
            healthy_driven_sidebands_mps2: sidebands(&healthy_spectrum, driven_hz, case.name)?,
            driver_sidebands_mps2: sidebands(&s, driver_hz, case.name)?,
            healthy_driver_sidebands_mps2: sidebands(&healthy_spectrum, driver_hz, case.name)?,
            added_rms_mps2: added_rms,
            added_kurtosis: kurtosis(&added),
        });
    }
    Ok(FaultStudy {
        mesh_frequency_hz: mesh_hz,
        driver_shaft_hz: driver_hz,
        driven_shaft_hz: driven_hz,
        duration_s,
        sensor_rate_hz: rate_hz,
        model_rate_hz,
        cases: signatures,
    })
}

fn num_lcm(a: u64, b: u64) -> u64 {
    fn gcd(a: u64, b: u64) -> u64 {
        if b == 0 { a } else { gcd(b, a % b) }
    }
    a / gcd(a, b) * b
}

/// One figure per case (`fault_<name>`): the stiffness over a revolution vs healthy (and, for
/// the eccentricity, its transmission error), and the spectrum around the mesh frequency vs
/// healthy (log scale), with their tables.
pub fn fault_figures(study: &FaultStudy) -> Vec<Figure> {
    study
        .cases
        .iter()
        .map(|c| {
            let stem: &'static str = match c.name {
                "crack" => "fault_crack",
                "spall" => "fault_spall",
                "pitting" => "fault_pitting",
                "chip" => "fault_chip",
                "missing_tooth" => "fault_missing_tooth",
                _ => "fault_eccentricity",
            };
            let points = |ys: &[f64], scale: f64| -> Vec<(f64, f64)> {
                c.angle_deg.iter().zip(ys).map(|(&x, &y)| (x, y * scale)).collect()
            };
            let mut charts = vec![Chart::new(
                &format!("Mesh stiffness over one revolution of the driven gear: {}", c.description),
                "driver angle from driven tooth 0's entry into contact [deg]",
                "k_mesh [1e8 N/m]",
                vec![
                    Series {
                        label: "healthy".into(),
                        points: points(&c.healthy_stiffness_n_per_m, 1e-8),
                    },
                    Series {
                        label: c.name.into(),
                        points: points(&c.stiffness_n_per_m, 1e-8),
                    },
                ],
            )];
            if c.transmission_error_m.iter().any(|&e| e != 0.0) {
                charts.push(Chart::new(
                    "The stiffness is unchanged; the transmission error e along the line of action",
                    "driver angle from driven tooth 0's entry into contact [deg]",
                    "e [um]",
                    vec![Series {
                        label: "e = e_g sin(theta_g + phi_g)".into(),
                        points: points(&c.transmission_error_m, 1e6),
                    }],
                ));
            }
            let spectrum = |ys: &[f64]| -> Vec<(f64, f64)> {
                c.frequency_hz
                    .iter()
                    .zip(ys)
                    .map(|(&f, &a)| (f, a.max(1e-9)))
                    .collect()
            };
            let mut chart = Chart::new(
                &format!(
                    "Housing accelerometer (driver bearing, y, noise and ADC): mesh {} Hz, shafts {:.1} (driven) and {:.1} Hz (driver)",
                    study.mesh_frequency_hz, study.driven_shaft_hz, study.driver_shaft_hz
                ),
                "frequency [Hz]",
                "amplitude [m/s^2]",
                vec![
                    Series {
                        label: "healthy".into(),
                        points: spectrum(&c.healthy_spectrum_mps2),
                    },
                    Series {
                        label: c.name.into(),
                        points: spectrum(&c.spectrum_mps2),
                    },
                ],
            );
            chart.log_y = true;
            charts.push(chart);
            let model_points = |ys: &[f64]| -> Vec<(f64, f64)> {
                c.model_frequency_hz
                    .iter()
                    .zip(ys)
                    .map(|(&f, &a)| (f, a.max(1e-9)))
                    .collect()
            };
            let mut chart = Chart::new(
                "The same housing point without sensor noise and ADC (model, point samples)",
                "frequency [Hz]",
                "amplitude [m/s^2]",
                vec![
                    Series {
                        label: "healthy".into(),
                        points: model_points(&c.healthy_model_spectrum_mps2),
                    },
                    Series {
                        label: c.name.into(),
                        points: model_points(&c.model_spectrum_mps2),
                    },
                ],
            );
            chart.log_y = true;
            charts.push(chart);
            let height = 330 * charts.len() as u32;
            Figure {
                stem,
                charts,
                width_px: 1100,
                height_px: height,
                tables: vec![
                    Table {
                        file_name: format!("{stem}_stiffness.csv"),
                        columns: vec![
                            Column::new("driver_angle_deg", CellFormat::Abscissa, c.angle_deg.clone()),
                            Column::new(
                                "k_mesh_healthy_n_per_m",
                                CellFormat::Scientific,
                                c.healthy_stiffness_n_per_m.clone(),
                            ),
                            Column::new("k_mesh_n_per_m", CellFormat::Scientific, c.stiffness_n_per_m.clone()),
                            Column::new(
                                "transmission_error_m",
                                CellFormat::Scientific,
                                c.transmission_error_m.clone(),
                            ),
                        ],
                    },
                    Table {
                        file_name: format!("{stem}_model_spectrum.csv"),
                        columns: vec![
                            Column::new("frequency_hz", CellFormat::Abscissa, c.model_frequency_hz.clone()),
                            Column::new(
                                "healthy_amplitude_mps2",
                                CellFormat::Scientific,
                                c.healthy_model_spectrum_mps2.clone(),
                            ),
                            Column::new(
                                "amplitude_mps2",
                                CellFormat::Scientific,
                                c.model_spectrum_mps2.clone(),
                            ),
                        ],
                    },
                    Table {
                        file_name: format!("{stem}_spectrum.csv"),
                        columns: vec![
                            Column::new("frequency_hz", CellFormat::Abscissa, c.frequency_hz.clone()),
                            Column::new(
                                "healthy_amplitude_mps2",
                                CellFormat::Scientific,
                                c.healthy_spectrum_mps2.clone(),
                            ),
                            Column::new("amplitude_mps2", CellFormat::Scientific, c.spectrum_mps2.clone()),
                        ],
                    },
                ],
            }
        })
        .collect()
}

/// The summary table `fault_signatures.csv`: one row per case (in [`fault_cases`] order).
pub fn signature_table(study: &FaultStudy) -> Table {
    let col = |name: &str, f: &dyn Fn(&FaultSignature) -> f64| {
        Column::new(
            name,
            CellFormat::Scientific,
            study.cases.iter().map(f).collect(),
        )
    };
    Table {
        file_name: "fault_signatures.csv".into(),
        columns: vec![
            Column::new(
                "case",
                CellFormat::Integer,
                (0..study.cases.len()).map(|i| i as f64).collect(),
            ),
            col("max_stiffness_loss", &|c| c.max_stiffness_loss),
            col("mesh_line_mps2", &|c| c.mesh_line_mps2),
            col("driven_sidebands_mps2", &|c| c.driven_sidebands_mps2),
            col("healthy_driven_sidebands_mps2", &|c| {
                c.healthy_driven_sidebands_mps2
            }),
            col("driver_sidebands_mps2", &|c| c.driver_sidebands_mps2),
            col("healthy_driver_sidebands_mps2", &|c| {
                c.healthy_driver_sidebands_mps2
            }),
            col("model_mesh_line_mps2", &|c| c.model_mesh_line_mps2),
            col("model_driven_sidebands_mps2", &|c| {
                c.model_driven_sidebands_mps2
            }),
            col("healthy_model_driven_sidebands_mps2", &|c| {
                c.healthy_model_driven_sidebands_mps2
            }),
            col("model_driver_sidebands_mps2", &|c| {
                c.model_driver_sidebands_mps2
            }),
            col("healthy_model_driver_sidebands_mps2", &|c| {
                c.healthy_model_driver_sidebands_mps2
            }),
            col("added_rms_mps2", &|c| c.added_rms_mps2),
            col("added_kurtosis", &|c| c.added_kurtosis),
        ],
    }
}
