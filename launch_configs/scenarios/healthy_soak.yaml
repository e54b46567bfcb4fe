# A healthy gearbox for an hour under changing load and speed: a diagnostic node must raise
# no alarm. At realtime factor 20 the hour runs in three minutes; the bench publishes /clock,
# so a node under test with use_sim_time follows it.
#   gearbox_sim scenario run launch_configs/scenarios/healthy_soak.yaml -- <your node>
name: healthy_soak
description: healthy, one hour, load 40..100 N m and speed 1500..2500 rpm; no alarm allowed
duration_s: 3600
realtime_factor: 20
params:
  imu_rate_hz: 500          # the IMU topic is not what is tested: keep the load low
timeline:
  crack_depth_m:
    - {at_s: 0, value: 0.0}
  load_torque_nm:
    - {at_s: 0, value: 60}
    - {at_s: 600, value: 40, change: step}
    - {at_s: 1200, value: 100, change: step}
    - {at_s: 1800, value: 100}
    - {at_s: 2400, value: 60}          # a ten-minute ramp down
  driver_speed_rpm:
    - {at_s: 0, value: 2000}
    - {at_s: 900, value: 2000}
    - {at_s: 1000, value: 2500}        # ramps up over 100 s
    - {at_s: 2700, value: 1500, change: step}
    - {at_s: 3300, value: 2000, change: step}
  noise_scale:
    - {at_s: 0, value: 1}
    - {at_s: 3000, value: 2, change: step}   # a noisier sensor for the last 10 minutes
watch:
  - {topic: /diagnostics, type: diagnostics, status: "gear_monitor: gear mesh"}
criteria:
  stale_timeout_s: 5
  startup_grace_s: 20
  max_flaps_per_hour: 0
  severities:
    - {name: incipient, depth_m: 0.001, level: warn, max_false_alarms_per_hour: 0}
