# A class-balanced multi-fault dataset (gearbox_sim dataset --spec THIS): can a classifier
# tell the gear faults apart (docs/design/faults.md)?
#
# Six classes with the same number of runs each: healthy, root crack, spall, pitting, chip
# (tooth breakage) and a missing tooth, all on tooth 0 of the driven gear, each with its
# severity drawn per run within its band. The labels say which fault (the group label and
# fault_kinds), which gear and tooth ({kind}_gear, {kind}_tooth) and how severe (crack_depth_m,
# spall_depth_m, pitting_count, chip_length_m, ...; docs/datasets.md). Every class covers the
# same operating points and draws the sensor part and noise seed, so that a classifier has to
# learn the fault, not the operating point or the sensor.
#
# Not yet in this spec: the nuisance factors of issue 15 (speed drift and jitter, load ripple,
# sensor gain and mounting variation between runs) are not built yet; the runs are at steady
# speed and load, which makes the classes easier to tell apart than real data would.
#
# Speeds 1000/2000/2500 rpm keep the fast integrator (see dataset_balanced.yaml).
# Size: 6 classes x 3 speeds x 2 loads x 2 repeats = 72 runs x 2 s.
name: multi_fault
seed: 2027
duration_s: 2.0
raw_windows: false
bags: false
parameters:
  features.window_revolutions: 8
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
