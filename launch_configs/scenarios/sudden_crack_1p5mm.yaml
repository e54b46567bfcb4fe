# A tooth that cracks 1.5 mm deep at once after 30 healthy seconds (a one-minute scenario
# that runs in 15 s: short enough for every CI run). The node must warn within 5 s and
# stay quiet before. The reference node (crates/ros/examples/diagnostic_node.rs) passes it.
name: sudden_crack_1p5mm
description: healthy 30 s, then a sudden 1.5 mm crack, 30 s more
duration_s: 60
realtime_factor: 4
params:
  imu_rate_hz: 500
timeline:
  crack_depth_m:
    - {at_s: 0, value: 0.0}
    - {at_s: 30, value: 0.0015, change: step}
watch:
  - {topic: /diagnostics, type: diagnostics, status: "gear_monitor: gear mesh"}
criteria:
  stale_timeout_s: 5
  startup_grace_s: 12
  severities:
    - {name: 1.5 mm, depth_m: 0.0015, level: warn, max_delay_s: 5}
