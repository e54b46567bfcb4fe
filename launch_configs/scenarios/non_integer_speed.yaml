# A speed at which a revolution is not a whole number of samples: 1789 rpm at the driver is
# 35.78 Hz at the cracked driven gear, 558.97 samples per revolution at the default 20 kHz
# sensor rate. A node that assumes whole revolutions per window (or a TSA that rounds) smears
# the crack's impulse. A 1.5 mm crack at 60 s.
name: non_integer_speed
description: driver at 1789 rpm (non-integer samples per revolution), 1.5 mm crack at 60 s
duration_s: 180
realtime_factor: 4
params:
  imu_rate_hz: 500
  driver_speed_rpm: 1789.0
timeline:
  crack_depth_m:
    - {at_s: 0, value: 0.0}
    - {at_s: 60, value: 0.0015, change: step}
watch:
  - {topic: /diagnostics, type: diagnostics, status: "gear_monitor: gear mesh"}
criteria:
  stale_timeout_s: 5
  startup_grace_s: 12
  severities:
    - {name: 1.5 mm, depth_m: 0.0015, level: warn, max_delay_s: 10}
