/* stub of PX4 platforms/common/include/px4_platform_common/log.h */
#pragma once
extern "C" void px4_log_stub(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
#define PX4_ERR(...) px4_log_stub(__VA_ARGS__)
#define PX4_WARN(...) px4_log_stub(__VA_ARGS__)
#define PX4_INFO(...) px4_log_stub(__VA_ARGS__)
#define PX4_OK 0
#define PX4_ERROR (-1)
