// stub of ardupilot libraries/GCS_MAVLink/GCS.h: GCS_SEND_TEXT(severity, fmt, ...)
#pragma once
enum MAV_SEVERITY { MAV_SEVERITY_EMERGENCY, MAV_SEVERITY_ALERT, MAV_SEVERITY_CRITICAL, MAV_SEVERITY_ERROR,
                    MAV_SEVERITY_WARNING, MAV_SEVERITY_NOTICE, MAV_SEVERITY_INFO, MAV_SEVERITY_DEBUG };
void gcs_send_text_stub(MAV_SEVERITY severity, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
#define GCS_SEND_TEXT(severity, format, args...) gcs_send_text_stub(severity, format, ##args)
