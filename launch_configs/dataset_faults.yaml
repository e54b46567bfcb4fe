# A class-balanced multi-fault dataset (gearbox_sim dataset --spec THIS): can a classifier
# tell the gear faults apart (docs/design/faults.md)?
#
# Seven classes with the same number of runs each: healthy, root crack, spall, pitting, chip
# (tooth breakage) and a missing tooth, all on tooth 0 of the driven gear, and a run-out
# (eccentricity) of the driven gear, each with its severity drawn per run within its band. The labels say which fault (the group label and
# fault_kinds), which gear and tooth ({kind}_gear, {kind}_tooth) and how severe (crack_depth_m,
# spall_depth_m, pitting_count, chip_length_m, ...; docs/datasets.md). Every class covers the
# same operating points and draws the sensor part and noise seed, so that a classifier has to
# learn the fault, not the operating point or the sensor.
#
# Nuisances (docs/design/nuisances.md), the same in every class, drawn per run from a seed
# derived from the run seed (the labels record the draws: nuisance_*, sensor_gain_*,
# sensor_misalignment_*): the speed is never steady and the load never constant, and no two
# sensors read alike, so that a classifier cannot lean on a perfectly steady operating point
# or one unit's calibration. Moderate values, of the order real test rigs and plants show:
#   - speed drift 0.3 % RMS below 0.5 Hz (a speed-controlled drive regulating to a fraction of
#     a percent; over a 2 s run it is mostly an offset of a few rpm and a slow slope),
#   - speed jitter 0.1 % RMS up to 20 Hz (drive ripple, coupling and belt irregularity),
#   - load noise 2 % RMS up to 10 Hz (a brake or process load that is not constant),
#   - load ripple at orders 1 and 2 of the driven (load) shaft, 1 % and 0.5 % (misaligned
#     coupling, shaft bow),
#   - each sensor's gain within 2 % (1 sigma; accelerometer sensitivity tolerances are
#     +-5..10 % before calibration) and its axes within 1 deg (0.0175 rad per component, a
#     stud or adhesive mount on a hand-finished pad).
# These values keep every fault's signature but move every indicator a little, which is the
# point: together with the sensor choice they make the classes harder to separate than at
# steady speed and load.
#
# The speed fluctuation runs the general RK4 (the fast integrator needs a constant speed): a
# run costs several times more than at steady speed (docs/design/nuisances.md, Cost).
# Size: 7 classes x 3 speeds x 2 loads x 2 repeats = 84 runs x 2 s.
name: multi_fault
seed: 2027
duration_s: 2.0
raw_windows: false
bags: false
parameters:
  features.window_revolutions: 8
  nuisance.speed_drift.rms_fraction: 0.003
  nuisance.speed_drift.bandwidth_hz: 0.5
  nuisance.speed_jitter.rms_fraction: 0.001
  nuisance.speed_jitter.bandwidth_hz: 20.0
  nuisance.load_noise.rms_fraction: 0.02
  nuisance.load_noise.bandwidth_hz: 10.0
  nuisance.load_ripple.shaft: driven
  nuisance.load_ripple.orders: [1.0, 2.0]
  nuisance.load_ripple.amplitudes_fraction: [0.01, 0.005]
  nuisance.sensor.driver.gain_sigma: 0.02
  nuisance.sensor.driver.misalignment_sigma_rad: 0.0175
  nuisance.sensor.driven.gain_sigma: 0.02
  nuisance.sensor.driven.misalignment_sigma_rad: 0.0175
groups:
  - label: healthy
    repeats: 2
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 80.0]
    random:
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: crack
    repeats: 2
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 80.0]
    random:
      crack_depth_m: {uniform: [0.0006, 0.0018]}
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: spall
    repeats: 2
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 80.0]
    random:
      spall.depth_m: {uniform: [0.0001, 0.0004]}
      spall.width_m: {uniform: [0.004, 0.016]}
      spall.center_offset_m: {uniform: [-0.0008, 0.0008]}
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: pitting
    repeats: 2
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 80.0]
    random:
      pitting.count: {choice: [10, 20, 40, 80]}
      pitting.seed: {choice: [1, 2, 3, 4, 5, 6, 7, 8]}
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: chip
    repeats: 2
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 80.0]
    random:
      chip.length_m: {uniform: [0.0005, 0.0015]}
      chip.width_m: {uniform: [0.005, 0.02]}
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: missing_tooth
    repeats: 2
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 80.0]
      missing_tooth.tooth: [0]
    random:
      sensor: {choice: [adxl1002, iis3dwb]}
  - label: eccentricity
    repeats: 2
    grid:
      driver_speed_rpm: [1000.0, 2000.0, 2500.0]
      load_torque_nm: [40.0, 80.0]
    random:
      # 10 to 50 um of run-out: from a well-centred gear to a loose fit on its shaft (the
      # model caps it at a tenth of the module, 0.2 mm).
      eccentricity.driven_m: {uniform: [0.00001, 0.00005]}
      eccentricity.driven_phase_rad: {uniform: [0.0, 6.283]}
      sensor: {choice: [adxl1002, iis3dwb]}
