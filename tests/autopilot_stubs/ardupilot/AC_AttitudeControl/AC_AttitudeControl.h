// stub of ardupilot libraries/AC_AttitudeControl/AC_AttitudeControl.h (only referenced)
#pragma once
class AC_AttitudeControl;
