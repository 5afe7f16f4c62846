// stub of ardupilot libraries/AP_AHRS/AP_AHRS_View.h (get_gyro_latest: body rates, rad/s)
#pragma once
#include <AP_Math/AP_Math.h>
class AP_AHRS_View
{
public:
    Vector3f get_gyro_latest(void) const;
};
