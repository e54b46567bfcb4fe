# Gear fault features computed over one window of one vibration channel.
# Amplitudes are one-sided spectral amplitudes 2|X_k|/N in m/s^2.

# stamp = end of the window; frame_id = the sensor frame.
std_msgs/Header header

# Vibration channel the features come from, e.g. "driver/accel_y".
string channel

# Gear whose shaft angle the time-synchronous average follows: "driver" or "driven".
string tracked_gear

# Start of the window, seconds since the start of the run.
float64 window_start_s
# Length of the window, s.
float64 window_duration_s
# Number of samples in the window.
uint32 sample_count
# Sample rate of the windowed signal, Hz.
float64 sample_rate_hz

# Statistics of the raw window.
# Root mean square about the mean, m/s^2.
float64 rms_mps2
# Fourth standardized moment (Gaussian 3, sine 1.5).
float64 kurtosis
# Peak absolute value over RMS.
float64 crest_factor
# Maximum minus minimum, m/s^2.
float64 peak_to_peak_mps2
# Third standardized moment.
float64 skewness

# Frequencies of the pair at the window's mean speed.
# Gear-mesh frequency, Hz.
float64 mesh_frequency_hz
# Rotation frequency of the tracked gear's shaft, Hz.
float64 tracked_shaft_frequency_hz
# Rotation frequency of the other gear's shaft, Hz.
float64 other_shaft_frequency_hz

# Number H of mesh harmonics analysed.
uint32 mesh_harmonic_count
# Number K of sideband orders analysed on each side of a mesh harmonic.
uint32 sideband_order_count

# Amplitude of mesh harmonics n = 1..H, m/s^2 (length H).
float64[] mesh_harmonic_amplitudes_mps2
# Sideband amplitudes at n f_mesh + k f_shaft, m/s^2, for the tracked and the other shaft.
# Length H * 2K, row-major [n in 1..H][k in -K..-1, 1..K]:
# index = (n - 1) * 2K + (k + K) for k < 0, and (n - 1) * 2K + (K + k - 1) for k > 0.
float64[] sideband_amplitudes_tracked_mps2
float64[] sideband_amplitudes_other_mps2

# Condition indicators (Lebold et al., MFPT 2000).
# Sum of sideband amplitudes around the mesh harmonics over the sum of those harmonics.
float64 sideband_energy_ratio
# Peak-to-peak of the time-synchronous average over the sum of mesh-harmonic amplitudes.
float64 fm0
# Kurtosis of the difference signal.
float64 fm4
# Sixth normalized moment of the difference signal.
float64 m6a
# Eighth normalized moment of the difference signal.
float64 m8a
# Kurtosis of the residual signal normalized by the run's mean residual variance.
float64 na4
# NA4 applied to the envelope of the band-passed time-synchronous average.
float64 nb4
# RMS of the difference signal over RMS of the regular signal.
float64 energy_ratio
# First-order sidebands around the fundamental mesh frequency over the TSA RMS.
float64 sideband_level_factor
# Mean of the two first-order sidebands around the fundamental mesh frequency, m/s^2.
float64 sideband_index
# Envelope-spectrum amplitude at the tracked shaft frequency, m/s^2.
float64 envelope_tracked_shaft_amplitude_mps2

# Whole revolutions of the tracked gear averaged in the time-synchronous average.
uint32 tsa_revolutions
