//! Expanding a spec into runs: the run list, each run's seed and settings, and shards.
//!
//! Order: groups in file order; inside a group, grid points in row-major order (the last grid
//! axis varies fastest), each repeated `repeats` times. A run's random draws and its noise seed
//! come from a `ChaCha8Rng` seeded with the spec seed on stream = the run index, so a run
//! depends only on the spec and its index, never on which process or shard runs it.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::DatasetError;
use super::spec::{CRACK_GEAR_AXIS, DatasetSpec, Draw, NOISE_SEED_AXIS, SENSOR_AXIS};
use gearbox_sim_core::config::{GearboxConfig, ParamValue, ValueSource};

/// One run of the sweep, fully determined.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPlan {
    /// Index of the run in the whole spec (0-based).
    pub index: u64,
    /// Index of its group.
    pub group: usize,
    /// Class label of its group.
    pub label: String,
    /// The run seed (first draw of the run's stream); recorded in the manifest.
    pub run_seed: u64,
    /// Seed of the sensors' noise.
    pub noise_seed: u64,
    /// The run's axis values in order: grid axes, then random axes.
    pub settings: Vec<(String, ParamValue)>,
}

/// A shard: this process runs the runs whose index is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index (a Kubernetes `JOB_COMPLETION_INDEX`, a `SLURM_ARRAY_TASK_ID`).
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl Shard {
    /// Parses `K/N` with 0 <= K < N.
    pub fn parse(text: &str) -> Result<Self, DatasetError> {
        let bad = |reason: &str| DatasetError::Shard {
            value: text.to_string(),
            reason: reason.to_string(),
        };
        let (k, n) = text.split_once('/').ok_or_else(|| bad("must be K/N"))?;
        let index: u64 = k.trim().parse().map_err(|_| bad("K must be an integer"))?;
        let count: u64 = n.trim().parse().map_err(|_| bad("N must be an integer"))?;
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index >= count {
            return Err(bad("K must be in 0..N"));
        }
        Ok(Shard { index, count })
    }

    /// Whether run `run_index` belongs to this shard.
    pub fn contains(&self, run_index: u64) -> bool {
        run_index % self.count == self.index
    }
}

fn draw(rng: &mut ChaCha8Rng, how: &Draw) -> ParamValue {
    match how {
        Draw::Uniform { low, high } => ParamValue::Double(rng.random_range(*low..*high)),
        Draw::UniformInt { low, high } => ParamValue::Integer(rng.random_range(*low..=*high)),
        Draw::Choice(values) => values[rng.random_range(0..values.len())].clone(),
    }
}

/// The rng of run `index`: the spec seed, stream = index.
fn run_rng(spec_seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(spec_seed);
    rng.set_stream(index);
    rng
}

/// Plans run `index` of `spec` (None past the last run).
pub fn plan_run(spec: &DatasetSpec, index: u64) -> Option<RunPlan> {
    let mut first = 0u64;
    for (group_index, group) in spec.groups.iter().enumerate() {
        let count = group.run_count();
        if index >= first + count {
            first += count;
            continue;
        }
        let within = index - first;
        let mut point = within / u64::from(group.repeats);
        let mut settings: Vec<(String, ParamValue)> =
            vec![(String::new(), ParamValue::Bool(false)); group.grid.len()];
        for (slot, (axis, values)) in group.grid.iter().enumerate().rev() {
            let n = values.len() as u64;
            settings[slot] = (axis.clone(), values[(point % n) as usize].clone());
            point /= n;
        }
        let mut rng = run_rng(spec.seed, index);
        let run_seed = rng.next_u64();
        for (axis, how) in &group.random {
            settings.push((axis.clone(), draw(&mut rng, how)));
        }
        // Drawn after the axes so that adding a noise-seed axis leaves the other draws alone.
        let mut noise_seed = rng.next_u64() >> 1;
        // A seed fixed for every run (`parameters.seed`), or one of this run's axes.
        let fixed = spec.parameters.iter().filter(|(name, _)| name == "seed");
        let axis = settings
            .iter()
            .filter(|(a, _)| a == NOISE_SEED_AXIS || a == "seed");
        if let Some((_, v)) = fixed.chain(axis).last()
            && let Some(seed) = v.as_i64()
        {
            noise_seed = seed as u64;
        }
        return Some(RunPlan {
            index,
            group: group_index,
            label: group.label.clone(),
            run_seed,
            noise_seed,
            settings,
        });
    }
    None
}

/// Every run of the spec, in index order.
pub fn plan_runs(spec: &DatasetSpec) -> Vec<RunPlan> {
    (0..spec.run_count())
        .filter_map(|i| plan_run(spec, i))
        .collect()
}

/// The validated configuration of a run: defaults, then the spec's `parameters`, then the
/// run's axes, then its noise seed. Errors name the run and the key.
pub fn run_config(spec: &DatasetSpec, plan: &RunPlan) -> Result<GearboxConfig, DatasetError> {
    let source = ValueSource::Configuration;
    let mut config = GearboxConfig::default();
    let config_error =
        |key: String, error: gearbox_sim_core::config::ConfigError| DatasetError::RunConfig {
            run: plan.index,
            key,
            reason: error.to_string(),
        };
    for (name, value) in &spec.parameters {
        config
            .apply(name, value, &source)
            .map_err(|e| config_error(format!("parameters.{name}"), e))?;
    }
    let group_at = format!("groups[{}]", plan.group);
    for (axis, value) in &plan.settings {
        let at = format!("{group_at}.{axis} = {value}");
        match axis.as_str() {
            SENSOR_AXIS => {
                let name = value.as_str().ok_or_else(|| DatasetError::RunConfig {
                    run: plan.index,
                    key: at.clone(),
                    reason: "a sensor preset name is a string".into(),
                })?;
                let preset: gearbox_sim_core::sensor::SensorPreset =
                    name.parse()
                        .map_err(|e: gearbox_sim_core::sensor::SensorError| {
                            DatasetError::RunConfig {
                                run: plan.index,
                                key: at.clone(),
                                reason: e.to_string(),
                            }
                        })?;
                config.sensors.driver.preset = preset;
                config.sensors.driven.preset = preset;
            }
            NOISE_SEED_AXIS | "seed" => {
                if value.as_i64().is_none_or(|s| s < 0) {
                    return Err(DatasetError::RunConfig {
                        run: plan.index,
                        key: at,
                        reason: "a noise seed is a non-negative integer".into(),
                    });
                }
            }
            CRACK_GEAR_AXIS => config
                .apply("crack.gear", value, &source)
                .map_err(|e| config_error(at.clone(), e))?,
            name => config
                .apply(name, value, &source)
                .map_err(|e| config_error(at.clone(), e))?,
        }
    }
    config.sensors.seed = plan.noise_seed;
    super::nuisance::seed_run(spec, plan, &mut config);
    config.validate().map_err(|e| {
        let settings: Vec<String> = plan
            .settings
            .iter()
            .map(|(axis, value)| format!("{group_at}.{axis} = {value}"))
            .collect();
        config_error(settings.join(", "), e)
    })?;
    if !(config.sensors.driver.enabled || config.sensors.driven.enabled) {
        return Err(DatasetError::RunConfig {
            run: plan.index,
            key: "parameters.sensor.driver.enabled".into(),
            reason: "no sensor is fitted: a dataset needs sensor windows".into(),
        });
    }
    Ok(config)
}
