# One active gear fault (ground truth): which kind, which gear, which tooth, how severe.
# SI units (REP-103); a field a kind has no use for is 0. Zero severity is healthy and is not
# listed.

# Kind: "crack", "spall", "pitting", "chip" or "missing_tooth" (docs/model.md); a fault of a
# whole gear (e.g. "eccentricity") has tooth = -1.
string kind
# Gear that carries it: "driver" or "driven".
string gear
# Index of the faulty tooth on that gear (0-based), -1 for a fault of the whole gear.
int32 tooth

# Depth, m: the crack at its deepest point, the spall, each pit.
float64 depth_m
# Length, m: the spall along the profile, the chip down from the tip circle, the largest pit
# radius.
float64 length_m
# Width across the face, m: the spall, the chip.
float64 width_m
# Number of pits (pitting).
uint32 count

# Amplitude, m, and phase, rad, of a fault of a whole gear (e.g. eccentricity).
float64 amplitude_m
float64 phase_rad
