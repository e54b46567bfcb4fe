# Crack growth while the load changes: stepwise growth (0.4 mm every five minutes up to 2 mm)
# under load steps between 40 and 120 N m. Load changes move the indicators too; the node must
# still warn from 1.2 mm and never alarm before.
name: growth_varying_load
description: stepwise growth to 2 mm over 30 min under load steps 40..120 N m
duration_s: 2100
realtime_factor: 20
params:
  imu_rate_hz: 500
timeline:
  crack_depth_m:
    - {at_s: 0, value: 0.0}
    - {at_s: 300, value: 0.0004, change: step}
    - {at_s: 600, value: 0.0008, change: step}
    - {at_s: 900, value: 0.0012, change: step}
    - {at_s: 1200, value: 0.0016, change: step}
    - {at_s: 1500, value: 0.002, change: step}
  load_torque_nm:
    - {at_s: 0, value: 60}
    - {at_s: 150, value: 120, change: step}
    - {at_s: 450, value: 40, change: step}
    - {at_s: 750, value: 90, change: step}
    - {at_s: 1050, value: 40, change: step}
    - {at_s: 1350, value: 120, change: step}
    - {at_s: 1650, value: 60, change: step}
watch:
  - {topic: /diagnostics, type: diagnostics, status: "gear_monitor: gear mesh"}
criteria:
  stale_timeout_s: 5
  startup_grace_s: 20
  severities:
    - {name: 1.2 mm, depth_m: 0.0012, level: warn, max_delay_s: 120}
