// stub of ardupilot libraries/AP_HAL/AP_HAL.h: AP_HAL::micros64()
#pragma once
#include <stdint.h>
namespace AP_HAL
{
uint64_t micros64();
}
