/* stub of PX4 platforms/common/uORB/SubscriptionCallback.hpp: SubscriptionCallbackWorkItem
 * schedules its work item on every publication */
#pragma once
#include <uORB/Subscription.hpp>
#include <px4_platform_common/px4_work_queue/WorkItem.hpp>
namespace uORB
{
class SubscriptionCallbackWorkItem : public Subscription
{
public:
	SubscriptionCallbackWorkItem(px4::WorkItem *work_item, const orb_metadata *meta, uint8_t instance = 0)
		: Subscription(meta, instance), _work_item(work_item) {}
	bool registerCallback();
	void unregisterCallback();
private:
	px4::WorkItem *_work_item;
};
} // namespace uORB
