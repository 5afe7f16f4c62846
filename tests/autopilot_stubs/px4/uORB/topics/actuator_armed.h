/* stub of the topic generated from PX4 msg/ActuatorArmed.msg */
#pragma once
#include <uORB/uORB.h>
struct actuator_armed_s {
	uint64_t timestamp;
	bool armed;
	bool prearmed;
	bool ready_to_arm;
	bool lockdown;
	bool kill;
	bool termination;
	bool in_esc_calibration_mode;
};
ORB_DECLARE(actuator_armed);
