# The seed's gearbox (Nguyen et al. 2025, Table 2), healthy, at 60 N m and 2000 rpm.
/gearbox/gearbox_sim:
  ros__parameters:
    crack_depth_m: 0.0
    load_torque_nm: 60.0
    driver_speed_rpm: 2000.0
    hardware_id: "gearbox_sim:healthy"
/**:
  ros__parameters:
    use_sim_time: false
