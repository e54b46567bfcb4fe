//! Re-timing of the model's samples onto a sensor's clock: when sensors are fitted, their
//! output data rate need not be the model's (the IIS3DWB's 26.667 kHz against 20 kHz), so a
//! row per sensor sample takes the model sample interpolated at that instant
//! ([`super::interpolate_sample`], and here the housing and band-limited values it leaves at
//! the earlier sample: [`interpolate_row`]). Without sensors the model samples pass unchanged.

use std::collections::VecDeque;

use super::{Block, interpolate_sample};
use crate::physics::{DynamicsSample, GearSide};
use crate::sensor::SensorSample;

/// Weights closer than this to 0 take the earlier model sample as it is (the two clocks
/// coincide there; interpolation would only add rounding).
const SAME_INSTANT: f64 = 1e-9;

/// Pairs each sample of the primary (first fitted) sensor with the model sample at its
/// instant and the other sensor's sample of the same index. Feed it every block in order.
#[derive(Debug, Clone)]
pub struct SensorClock {
    fitted: Vec<GearSide>,
    model: VecDeque<DynamicsSample>,
    sensors: [VecDeque<SensorSample>; 2],
}

impl SensorClock {
    /// A clock following the first of `fitted` (`[driver, driven]` order); with none fitted the
    /// rows are the model samples themselves. The fitted sensors must share one output rate.
    pub fn new(fitted: Vec<GearSide>) -> Self {
        Self {
            fitted,
            model: VecDeque::new(),
            sensors: [VecDeque::new(), VecDeque::new()],
        }
    }

    /// The fitted sensors, in row order.
    pub fn fitted(&self) -> &[GearSide] {
        &self.fitted
    }

    /// Takes the model and sensor samples of `block` (leaving them empty).
    pub fn push(&mut self, block: &mut Block) {
        self.model.extend(block.model.drain(..));
        for side in &self.fitted {
            let i = side.index();
            self.sensors[i].extend(block.sensors[i].drain(..));
        }
    }

    /// The next row: the model sample at the primary sensor's next instant, with one sample of
    /// each fitted sensor appended to `sensors` (cleared first). `None` until more blocks come.
    pub fn next_row(&mut self, sensors: &mut Vec<SensorSample>) -> Option<DynamicsSample> {
        sensors.clear();
        let Some(&primary) = self.fitted.first() else {
            return self.model.pop_front();
        };
        let t = self.sensors[primary.index()].front()?.time_s;
        // Drop model samples that no later sensor instant needs.
        while self.model.len() >= 2 && self.model[1].time_s <= t {
            self.model.pop_front();
        }
        let (Some(a), Some(b)) = (self.model.front(), self.model.get(1)) else {
            return None;
        };
        let w = (t - a.time_s) / (b.time_s - a.time_s);
        let model = if w.abs() < SAME_INSTANT {
            *a
        } else {
            interpolate_row(a, b, w)
        };
        sensors.extend(
            self.fitted
                .iter()
                .filter_map(|side| self.sensors[side.index()].pop_front()),
        );
        Some(model)
    }
}

/// The model sample at weight `w` between `a` and `b`: [`interpolate_sample`], with the housing
/// and band-limited values (which it takes from `a`) linearly interpolated too, so that every
/// continuous CSV column is interpolated the same way.
pub fn interpolate_row(a: &DynamicsSample, b: &DynamicsSample, w: f64) -> DynamicsSample {
    let mix = |x: f64, y: f64| x + (y - x) * w;
    let mix2 = |x: [f64; 2], y: [f64; 2]| [mix(x[0], y[0]), mix(x[1], y[1])];
    let mix22 = |x: [[f64; 2]; 2], y: [[f64; 2]; 2]| [mix2(x[0], y[0]), mix2(x[1], y[1])];
    DynamicsSample {
        housing_rigid_displacement_m: mix2(
            a.housing_rigid_displacement_m,
            b.housing_rigid_displacement_m,
        ),
        housing_rigid_velocity_mps: mix2(
            a.housing_rigid_velocity_mps,
            b.housing_rigid_velocity_mps,
        ),
        housing_point_displacement_m: mix22(
            a.housing_point_displacement_m,
            b.housing_point_displacement_m,
        ),
        housing_point_accel_mps2: mix22(a.housing_point_accel_mps2, b.housing_point_accel_mps2),
        bearing_forces_n: std::array::from_fn(|i| {
            mix(a.bearing_forces_n[i], b.bearing_forces_n[i])
        }),
        band_limited_driver_displacement_m: mix2(
            a.band_limited_driver_displacement_m,
            b.band_limited_driver_displacement_m,
        ),
        band_limited_driven_displacement_m: mix2(
            a.band_limited_driven_displacement_m,
            b.band_limited_driven_displacement_m,
        ),
        band_limited_driver_accel_mps2: mix2(
            a.band_limited_driver_accel_mps2,
            b.band_limited_driver_accel_mps2,
        ),
        band_limited_driven_accel_mps2: mix2(
            a.band_limited_driven_accel_mps2,
            b.band_limited_driven_accel_mps2,
        ),
        band_limited_housing_displacement_m: mix22(
            a.band_limited_housing_displacement_m,
            b.band_limited_housing_displacement_m,
        ),
        band_limited_housing_accel_mps2: mix22(
            a.band_limited_housing_accel_mps2,
            b.band_limited_housing_accel_mps2,
        ),
        ..interpolate_sample(a, b, w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(time_s: f64, force_n: f64) -> DynamicsSample {
        DynamicsSample {
            time_s,
            mesh_force_n: force_n,
            ..DynamicsSample::default()
        }
    }

    fn sensor(index: u64, time_s: f64) -> SensorSample {
        SensorSample {
            index,
            time_s,
            accel_mps2: [index as f64, 0.0, 0.0],
        }
    }

    #[test]
    fn without_sensors_the_model_samples_pass_unchanged() {
        let mut clock = SensorClock::new(Vec::new());
        let mut block = Block {
            model: vec![model(0.0, 1.0), model(0.1, 2.0)],
            ..Block::default()
        };
        clock.push(&mut block);
        assert!(block.model.is_empty());
        let mut sensors = Vec::new();
        assert_eq!(clock.next_row(&mut sensors), Some(model(0.0, 1.0)));
        assert_eq!(clock.next_row(&mut sensors), Some(model(0.1, 2.0)));
        assert_eq!(clock.next_row(&mut sensors), None);
    }

    #[test]
    fn rows_follow_the_sensor_clock_with_the_model_interpolated() {
        // Model at 10 Hz, sensor at 4 Hz: instants 0, 0.25, 0.5 fall on, between, on.
        let mut clock = SensorClock::new(vec![GearSide::Driven]);
        let mut block = Block {
            model: (0..=6).map(|k| model(k as f64 * 0.1, k as f64)).collect(),
            sensors: [
                Vec::new(),
                (0..3).map(|k| sensor(k, k as f64 * 0.25)).collect(),
            ],
            ..Block::default()
        };
        clock.push(&mut block);
        let mut sensors = Vec::new();
        let first = clock.next_row(&mut sensors).unwrap();
        assert_eq!(first, model(0.0, 0.0));
        assert_eq!(sensors, [sensor(0, 0.0)]);
        let second = clock.next_row(&mut sensors).unwrap();
        assert!((second.time_s - 0.25).abs() < 1e-12);
        assert!((second.mesh_force_n - 2.5).abs() < 1e-12);
        assert_eq!(sensors, [sensor(1, 0.25)]);
        let third = clock.next_row(&mut sensors).unwrap();
        assert!((third.mesh_force_n - 5.0).abs() < 1e-9);
        // No sensor sample left: wait for the next block.
        assert_eq!(clock.next_row(&mut sensors), None);
    }

    // Every continuous value a CSV column shows is interpolated, the housing and band-limited
    // ones included.
    #[test]
    fn housing_and_band_limited_values_are_interpolated_too() {
        let a = DynamicsSample {
            housing_point_accel_mps2: [[2.0, 4.0], [6.0, 8.0]],
            band_limited_driver_accel_mps2: [10.0, -10.0],
            band_limited_housing_displacement_m: [[1.0, 1.0], [1.0, 1.0]],
            bearing_forces_n: [100.0; 4],
            ..model(0.0, 0.0)
        };
        let b = DynamicsSample {
            housing_point_accel_mps2: [[4.0, 8.0], [12.0, 16.0]],
            band_limited_driver_accel_mps2: [20.0, -20.0],
            band_limited_housing_displacement_m: [[3.0, 3.0], [3.0, 3.0]],
            bearing_forces_n: [200.0; 4],
            ..model(0.1, 1.0)
        };
        let mid = interpolate_row(&a, &b, 0.5);
        assert_eq!(mid.housing_point_accel_mps2, [[3.0, 6.0], [9.0, 12.0]]);
        assert_eq!(mid.band_limited_driver_accel_mps2, [15.0, -15.0]);
        assert_eq!(
            mid.band_limited_housing_displacement_m,
            [[2.0, 2.0], [2.0, 2.0]]
        );
        assert_eq!(mid.bearing_forces_n, [150.0; 4]);
        assert_eq!(mid.mesh_force_n, 0.5);
        assert_eq!(interpolate_row(&a, &b, 0.0), a);
    }

    #[test]
    fn a_row_waits_for_the_model_sample_after_its_instant() {
        let mut clock = SensorClock::new(vec![GearSide::Driver]);
        let mut block = Block {
            model: vec![model(0.0, 0.0)],
            sensors: [vec![sensor(0, 0.05)], Vec::new()],
            ..Block::default()
        };
        clock.push(&mut block);
        let mut sensors = Vec::new();
        assert_eq!(clock.next_row(&mut sensors), None);
        block.model = vec![model(0.1, 1.0)];
        clock.push(&mut block);
        let row = clock.next_row(&mut sensors).unwrap();
        assert!((row.mesh_force_n - 0.5).abs() < 1e-12);
        assert_eq!(sensors.len(), 1);
    }
}
