/* stub of the topics generated from PX4 msg/VehicleTorqueSetpoint.msg (# TOPICS
 * vehicle_torque_setpoint vehicle_torque_setpoint_virtual_fw vehicle_torque_setpoint_virtual_mc,
 * plus the _baseline topic the integration adds) */
#pragma once
#include <uORB/uORB.h>
struct vehicle_torque_setpoint_s {
	uint64_t timestamp;
	uint64_t timestamp_sample;
	float xyz[3];
};
ORB_DECLARE(vehicle_torque_setpoint);
ORB_DECLARE(vehicle_torque_setpoint_virtual_mc);
ORB_DECLARE(vehicle_torque_setpoint_baseline);
