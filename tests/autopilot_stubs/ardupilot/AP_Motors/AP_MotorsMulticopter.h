// stub of ardupilot libraries/AP_Motors/AP_Motors_Class.h and AP_MotorsMulticopter.h: the
// spool state and the roll/pitch/yaw inputs with their feed-forward parts
#pragma once
class AP_Motors
{
public:
    enum class SpoolState : unsigned char {
        SHUT_DOWN = 0, GROUND_IDLE = 1, SPOOLING_UP = 2, THROTTLE_UNLIMITED = 3, SPOOLING_DOWN = 4,
    };
    SpoolState get_spool_state(void) const { return _spool_state; }
    float get_roll() const { return _roll_in; }
    float get_roll_ff() const { return _roll_in_ff; }
    float get_pitch() const { return _pitch_in; }
    float get_pitch_ff() const { return _pitch_in_ff; }
    float get_yaw() const { return _yaw_in; }
    float get_yaw_ff() const { return _yaw_in_ff; }
    void set_roll(float v) { _roll_in = v; }
    void set_pitch(float v) { _pitch_in = v; }
    void set_yaw(float v) { _yaw_in = v; }
protected:
    SpoolState _spool_state{SpoolState::SHUT_DOWN};
    float _roll_in{0}, _roll_in_ff{0}, _pitch_in{0}, _pitch_in_ff{0}, _yaw_in{0}, _yaw_in_ff{0};
};
class AP_MotorsMulticopter : public AP_Motors {};
