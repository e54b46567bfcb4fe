"""Wire types of the node's topics for Cyclone DDS, with the exact DDS names, in .msg field
order (sensor_msgs/Imu, diagnostic_msgs, rosgraph_msgs/Clock from Jazzy's common_interfaces;
gearbox_sim's own from msg/*.msg). Shared by the node's peer tests and the node bench."""

from dataclasses import dataclass

import cyclonedds.idl.types as t
from cyclonedds.core import Policy, Qos
from cyclonedds.idl import IdlStruct


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


def nanos(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: t.float64


@dataclass
class Bool(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64
    y: t.float64
    z: t.float64
    w: t.float64


@dataclass
class Imu(IdlStruct, typename="sensor_msgs::msg::dds_::Imu_"):
    header: Header
    orientation: Quaternion
    orientation_covariance: t.array[t.float64, 9]
    angular_velocity: Vector3
    angular_velocity_covariance: t.array[t.float64, 9]
    linear_acceleration: Vector3
    linear_acceleration_covariance: t.array[t.float64, 9]


@dataclass
class VibrationBatch(IdlStruct, typename="gearbox_sim::msg::dds_::VibrationBatch_"):
    header: Header
    sample_rate_hz: t.float64
    first_sample_index: t.uint64
    accel_x_mps2: t.sequence[t.float32]
    accel_y_mps2: t.sequence[t.float32]
    accel_z_mps2: t.sequence[t.float32]
    noise_stddev_mps2: t.float64


@dataclass
class GearFaultFeatures(IdlStruct, typename="gearbox_sim::msg::dds_::GearFaultFeatures_"):
    header: Header
    channel: str
    tracked_gear: str
    window_start_s: t.float64
    window_duration_s: t.float64
    sample_count: t.uint32
    sample_rate_hz: t.float64
    rms_mps2: t.float64
    kurtosis: t.float64
    crest_factor: t.float64
    peak_to_peak_mps2: t.float64
    skewness: t.float64
    mesh_frequency_hz: t.float64
    tracked_shaft_frequency_hz: t.float64
    other_shaft_frequency_hz: t.float64
    mesh_harmonic_count: t.uint32
    sideband_order_count: t.uint32
    mesh_harmonic_amplitudes_mps2: t.sequence[t.float64]
    sideband_amplitudes_tracked_mps2: t.sequence[t.float64]
    sideband_amplitudes_other_mps2: t.sequence[t.float64]
    sideband_energy_ratio: t.float64
    fm0: t.float64
    fm4: t.float64
    m6a: t.float64
    m8a: t.float64
    na4: t.float64
    nb4: t.float64
    energy_ratio: t.float64
    sideband_level_factor: t.float64
    sideband_index: t.float64
    envelope_tracked_shaft_amplitude_mps2: t.float64
    tsa_revolutions: t.uint32


@dataclass
class GearFault(IdlStruct, typename="gearbox_sim::msg::dds_::GearFault_"):
    kind: str
    gear: str
    tooth: t.int32
    depth_m: t.float64
    length_m: t.float64
    width_m: t.float64
    count: t.uint32
    amplitude_m: t.float64
    phase_rad: t.float64


@dataclass
class GearboxState(IdlStruct, typename="gearbox_sim::msg::dds_::GearboxState_"):
    header: Header
    crack_depth_m: t.float64
    crack_angle_rad: t.float64
    cracked_gear: str
    cracked_tooth: t.uint32
    load_torque_nm: t.float64
    driver_torque_nm: t.float64
    driver_speed_rad_s: t.float64
    driven_speed_rad_s: t.float64
    driver_angle_rad: t.float64
    driven_angle_rad: t.float64
    mesh_stiffness_n_per_m: t.float64
    mesh_deflection_m: t.float64
    mesh_force_n: t.float64
    pairs_in_contact: t.uint8
    driver_teeth_in_contact: t.sequence[t.uint32]
    driven_teeth_in_contact: t.sequence[t.uint32]
    cracked_tooth_in_contact: bool
    faults: t.sequence[GearFault]


@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str
    value: str


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: t.uint8
    name: str
    message: str
    hardware_id: str
    values: t.sequence[KeyValue]


@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header
    status: t.sequence[DiagnosticStatus]


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time
    level: t.uint8
    name: str
    msg: str
    file: str
    function: str
    line: t.uint32


XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)
BEST_EFFORT = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(2000), XCDR1)
RELIABLE = Qos(
    Policy.Reliability.Reliable(max_blocking_time=1_000_000_000),
    Policy.History.KeepLast(2000),
    XCDR1,
)
