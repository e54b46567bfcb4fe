# A crack that starts after ten healthy minutes and grows linearly to 2 mm over 40 minutes,
# then holds. The node must warn within five minutes of 1.2 mm and raise an error within five
# minutes of 2 mm, without alarms before.
name: slow_growth_2mm
description: healthy 600 s, linear growth 0 -> 2 mm over 2400 s, 2 mm held for 600 s
duration_s: 3600
realtime_factor: 20
params:
  imu_rate_hz: 500
timeline:
  crack_depth_m:
    - {at_s: 0, value: 0.0}
    - {at_s: 600, value: 0.0}          # onset
    - {at_s: 3000, value: 0.002}       # linear growth
watch:
  - {topic: /diagnostics, type: diagnostics, status: "gear_monitor: gear mesh"}
criteria:
  stale_timeout_s: 5
  startup_grace_s: 20
  severities:
    - {name: warn at 1.2 mm, depth_m: 0.0012, level: warn, max_delay_s: 300}
    - {name: error at 2 mm, depth_m: 0.002, level: error, max_delay_s: 300}
