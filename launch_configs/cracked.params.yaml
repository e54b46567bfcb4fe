# A 1.2 mm crack at 60 deg on tooth 0 of the driven gear (seed Sec. 3.2's middle case).
/gearbox:
  gearbox_sim:
    ros__parameters:
      crack_depth_m: 0.0012
      crack_angle_deg: 60.0
      crack: {gear: driven, tooth: 0}
      load_torque_nm: 60.0
      hardware_id: "gearbox_sim:cracked_1.2mm"
