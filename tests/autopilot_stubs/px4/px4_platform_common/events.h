/* stub of PX4 platforms/common/include/px4_platform_common/events.h: events::ID(name) and
 * events::send<Args...>(id, log_levels, message, args...) (Log from events_generated.h) */
#pragma once
#include <stddef.h>
#include <stdint.h>
namespace events
{
enum class Log : uint8_t { Emergency, Alert, Critical, Error, Warning, Notice, Info, Debug, Protocol, Disabled };
enum class LogInternal : uint8_t { Emergency, Alert, Critical, Error, Warning, Notice, Info, Debug, Protocol, Disabled };
struct LogLevels {
	LogLevels() {}
	LogLevels(Log external_level) : external(external_level), internal(static_cast<LogInternal>(external_level)) {}
	LogLevels(Log external_level, LogInternal internal_level) : external(external_level), internal(internal_level) {}
	Log external{Log::Info};
	LogInternal internal{LogInternal::Info};
};
template<size_t N>
constexpr uint32_t ID(const char (&name)[N]) { return static_cast<uint32_t>(N) | (1u << 24); }
void send_stub(uint32_t id, const LogLevels &log_levels, const char *message);
template<typename... Args>
inline void send(uint32_t id, const LogLevels &log_levels, const char *message, Args... args)
{
	static_assert(sizeof...(args) <= 4, "stub: up to four arguments");
	send_stub(id, log_levels, message);
}
} // namespace events
