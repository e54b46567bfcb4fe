/gearbox/gearbox_sim:
  ros__parameters:
    crack_depth_m: 0.0008
    load_torque_nm: 60.0
    torque_steps:
      at_s: [10.0, 20.0, 30.0]
      torque_nm: [90.0, 30.0, 60.0]
    hardware_id: "gearbox_sim:torque_steps"
