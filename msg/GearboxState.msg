# Ground truth of the simulated gear pair (labels for fault diagnosis). SI units (REP-103).

# stamp = simulation time of this state.
std_msgs/Header header

# Depth of the tooth-root crack, m (0 = healthy).
float64 crack_depth_m
# Angle of the crack path to the tooth centre line, rad.
float64 crack_angle_rad
# Gear that carries the cracked tooth: "driver" or "driven".
string cracked_gear
# Index of the cracked tooth on that gear (0-based).
uint32 cracked_tooth

# Load torque on the driven gear, N m.
float64 load_torque_nm
# Input torque on the driver gear, N m.
float64 driver_torque_nm
# Angular speed of the driver gear, rad/s.
float64 driver_speed_rad_s
# Angular speed of the driven gear, rad/s.
float64 driven_speed_rad_s
# Rotation angle of the driver gear, rad.
float64 driver_angle_rad
# Rotation angle of the driven gear, rad.
float64 driven_angle_rad

# Total mesh stiffness at this instant, N/m.
float64 mesh_stiffness_n_per_m
# Dynamic transmission error along the line of action, m (positive compresses the mesh).
float64 mesh_deflection_m
# Mesh force along the line of action, N.
float64 mesh_force_n
# Number of tooth pairs in contact.
uint8 pairs_in_contact
# Indices (0-based) of the driver's and the driven gear's teeth in contact.
uint32[] driver_teeth_in_contact
uint32[] driven_teeth_in_contact
# True while the cracked tooth is one of the teeth in contact.
bool cracked_tooth_in_contact

# Every active fault (the crack above included when its depth is > 0; spall, pitting, chip,
# missing tooth), as the engine simulates it at this instant (run-time changes included).
GearFault[] faults
