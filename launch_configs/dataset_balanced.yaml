# A class-balanced crack dataset for fault-diagnosis ML (gearbox_sim dataset --spec THIS).
#
# Five classes with the same number of runs each: healthy and four crack severities of the
# seed pair's driven gear (severed-tooth limit 2.94 mm; the seed paper sweeps 0..2.4 mm and
# shows a 1.2 mm crack). Real data is mostly healthy; synthetic data can be balanced (seed
# paper, Sec. 1). Every class covers the same operating points (3 speeds x 3 loads) and draws
# crack depth (within its band), crack angle, sensor part and noise seed per run, so that a
# classifier has to learn the crack, not the operating point or the sensor.
#
# Speeds: driver 1000/2000/2500 rpm turn the driven gear at 20/40/50 Hz, a whole number of
# fine samples per revolution, so the fast integrator applies (other speeds are valid but run
# about 5x slower on the general RK4).
#
# Size: 5 classes x 36 runs = 180 runs x 4 s = 12 simulated minutes.
name: balanced_crack_severity
seed: 2026
duration_s: 4.0
raw_windows: true
bags: false
parameters:
  # 8 revolutions of the driven gear: 0.2 s windows at 40 Hz, 10 to 25 windows per run.
  features.window_revolutions: 8
groups:
  - label: healthy
    repeats: 4
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 60.0, 80.0]
      crack_depth_m: [0.0]
    random:
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: incipient
    repeats: 4
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 60.0, 80.0]
    random:
      crack_depth_m: {uniform: [0.0002, 0.0006]}
      crack_angle_deg: {uniform: [50.0, 70.0]}
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: mild
    repeats: 4
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 60.0, 80.0]
    random:
      crack_depth_m: {uniform: [0.0006, 0.0012]}
      crack_angle_deg: {uniform: [50.0, 70.0]}
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: moderate
    repeats: 4
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 60.0, 80.0]
    random:
      crack_depth_m: {uniform: [0.0012, 0.0018]}
      crack_angle_deg: {uniform: [50.0, 70.0]}
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: severe
    repeats: 4
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 60.0, 80.0]
    random:
      crack_depth_m: {uniform: [0.0018, 0.0024]}
      crack_angle_deg: {uniform: [50.0, 70.0]}
      sensor: {choice: [adxl1002, iis3dwb]}
