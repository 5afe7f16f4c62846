// A host harness for an exported AC_CustomControl backend: minimal definitions of the stubbed
// APIs (a clock, the gyro, the parameter defaults), then scenarios driven by the test. Not
// ArduPilot: it checks the backend's own glue (u_b with feed-forward, u - ff returned, dt
// measured, reset on the ground) against the module called directly.
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>
#include <AP_HAL/AP_HAL.h>
#include <GCS_MAVLink/GCS.h>
#include BACKEND_HEADER

static uint64_t g_now_us = 0;
static Vector3f g_gyro;
static int g_texts = 0;
uint64_t AP_HAL::micros64() { return g_now_us; }
Vector3f AP_AHRS_View::get_gyro_latest(void) const { return g_gyro; }
void gcs_send_text_stub(MAV_SEVERITY, const char *fmt, ...) { (void)fmt; ++g_texts; }
void AP_Param::setup_object_defaults(const void *object_pointer, const struct GroupInfo *info)
{
    for (; info->idx != 0xFF; ++info) {
        unsigned char *p = static_cast<unsigned char *>(const_cast<void *>(object_pointer)) + info->offset;
        if (info->type == 1) {
            reinterpret_cast<AP_Float *>(p)->set(info->def_value);
        } else {
            reinterpret_cast<AP_Int8 *>(p)->set(static_cast<int8_t>(info->def_value));
        }
    }
}
AC_CustomControl::AC_CustomControl(AP_AHRS_View*&, AC_AttitudeControl*&, AP_MotorsMulticopter*&, float) {}

class Motors : public AP_MotorsMulticopter {
public:
    void set(float r, float rf, float p, float pf, float y, float yf, SpoolState s)
    {
        _roll_in = r; _roll_in_ff = rf; _pitch_in = p; _pitch_in_ff = pf; _yaw_in = y; _yaw_in_ff = yf;
        _spool_state = s;
    }
};

int main(int argc, char **argv)
{
    const int period_us = atoi(argv[1]);   // the scheduler's period
    const int idle_from = atoi(argv[2]);   // tick from which the motors are at GROUND_IDLE
    AP_AHRS_View ahrs_obj;
    AP_AHRS_View *ahrs = &ahrs_obj;
    AC_AttitudeControl *att = nullptr;
    Motors motors_obj;
    AP_MotorsMulticopter *motors = &motors_obj;
    AC_CustomControl frontend(ahrs, att, motors, DESIGN_DT);
    BACKEND backend(frontend, ahrs, att, motors, DESIGN_DT);
    MODULE_state ref;
    MODULE_init(&ref);
    for (int k = 0; k < 200; ++k) {
        g_now_us += static_cast<uint64_t>(period_us);
        const float r = 0.02f * sinf(0.05f * k), p = 0.03f * cosf(0.04f * k), y = 0.01f;
        const float rf = 0.004f, pf = -0.002f, yf = 0.001f;
        g_gyro = Vector3f(0.1f * sinf(0.03f * k), 0.2f * cosf(0.02f * k), 0.05f);
        const bool idle = k >= idle_from;
        motors_obj.set(r, rf, p, pf, y, yf, idle ? AP_Motors::SpoolState::GROUND_IDLE
                                                 : AP_Motors::SpoolState::THROTTLE_UNLIMITED);
        const Vector3f got = backend.update();
        // the reference: the module called directly with u_b = out + ff, the design's dt
        MODULE_inputs in;
        MODULE_outputs out;
        memset(&in, 0, sizeof(in));
        IN_FILL
        in.dt = static_cast<MODULE_real>(k == 0 ? DESIGN_DT : period_us * 1e-6f);
        in.engage = 1;
        int fault = 0;
        Vector3f want = Vector3f(r + rf, p + pf, y + yf) - Vector3f(rf, pf, yf);  // u_b - ff
        if (idle) {
            MODULE_init(&ref);  // the backend resets on the ground
        } else {
            fault = MODULE_step(&ref, &in, &out);
            want = OUT_EXPR;
        }
        printf("%d %d %.9g %.9g %.9g %.9g %.9g %.9g\n", k, fault, static_cast<double>(got.x),
               static_cast<double>(got.y), static_cast<double>(got.z), static_cast<double>(want.x),
               static_cast<double>(want.y), static_cast<double>(want.z));
    }
    printf("texts %d\n", g_texts);
    return 0;
}
