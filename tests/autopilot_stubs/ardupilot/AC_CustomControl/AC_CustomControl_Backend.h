// stub of ardupilot libraries/AC_CustomControl/AC_CustomControl_Backend.h: update() returns the
// roll, pitch, yaw outputs; reset() at the switch-on
#pragma once
#include "AC_CustomControl.h"
class AC_CustomControl_Backend
{
public:
    AC_CustomControl_Backend(AC_CustomControl& frontend, AP_AHRS_View*& ahrs, AC_AttitudeControl*& att_control,
                             AP_MotorsMulticopter*& motors, float dt) :
        _ahrs(ahrs), _att_control(att_control), _motors(motors), _frontend(frontend) { (void)dt; }
    virtual ~AC_CustomControl_Backend() {}
    virtual Vector3f update() = 0;
    virtual void reset() = 0;
    virtual void set_notch_sample_rate(float sample_rate) { (void)sample_rate; }
protected:
    AP_AHRS_View*& _ahrs;
    AC_AttitudeControl*& _att_control;
    AP_MotorsMulticopter*& _motors;
    AC_CustomControl& _frontend;
};
