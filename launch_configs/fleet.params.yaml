# One file for the whole fleet: wildcard values for all, fully qualified sections per gearbox.
/**:
  ros__parameters:
    load_torque_nm: 60.0
    driver_speed_rpm: 2000.0
/fleet/gearbox_1/gearbox_sim:
  ros__parameters:
    crack_depth_m: 0.0
    seed: 1
    hardware_id: "fleet:gearbox_1"
/fleet/gearbox_2/gearbox_sim:
  ros__parameters:
    crack_depth_m: 0.0008
    seed: 2
    hardware_id: "fleet:gearbox_2"
/fleet:
  gearbox_3:
    gearbox_sim:
      ros__parameters:
        crack_depth_m: 0.0016
        seed: 3
        hardware_id: "fleet:gearbox_3"
