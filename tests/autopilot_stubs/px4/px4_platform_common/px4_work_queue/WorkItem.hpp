/* stub of PX4 platforms/common/include/px4_platform_common/px4_work_queue/WorkItem.hpp and
 * WorkQueueManager.hpp (wq_config_t, wq_configurations::rate_ctrl) */
#pragma once
#include <stdint.h>
namespace px4
{
struct wq_config_t {
	const char *name;
	uint16_t stacksize;
	int8_t relative_priority;
};
namespace wq_configurations
{
static constexpr wq_config_t rate_ctrl{"wq:rate_ctrl", 3150, 0};
}
class WorkItem
{
public:
	WorkItem(const char *name, const wq_config_t &config) { (void)name; (void)config; }
	virtual ~WorkItem() = default;
	WorkItem(const WorkItem &) = delete;
	WorkItem &operator=(const WorkItem &) = delete;
	void ScheduleNow();
protected:
	virtual void Run() = 0;
};
} // namespace px4
