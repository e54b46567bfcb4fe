# Healthy for 30 s, then a linear growth to 2.5 mm over 600 s (the severed limit at 60 deg is
# 2.94 mm for the seed's driven gear).
/gearbox/gearbox_sim:
  ros__parameters:
    crack_depth_m: 0.0
    crack_growth:
      to_m: 0.0025
      start_s: 30.0
      duration_s: 600.0
    hardware_id: "gearbox_sim:crack_growth"
