# Every accelerometer sample at the full sensor rate, in batches.
# Acceleration is specific force in m/s^2 (REP-145): a sensor at rest with z up reads +g on z.

# stamp = time of the first sample of the batch; frame_id = the sensor frame.
std_msgs/Header header

# Output data rate of the sensor; sample i of the batch was taken at stamp + i / sample_rate_hz.
float64 sample_rate_hz

# Index of the first sample of this batch, counted from the start of the run (0),
# so that lost batches show as gaps.
uint64 first_sample_index

# Specific force along the sensor x, y and z axes, m/s^2; the three arrays have the same length.
float32[] accel_x_mps2
float32[] accel_y_mps2
float32[] accel_z_mps2

# Standard deviation of the white measurement noise per sample and axis, m/s^2.
float64 noise_stddev_mps2
