/* stub of PX4 platforms/common/uORB/Subscription.hpp */
#pragma once
#include <uORB/uORB.h>
namespace uORB
{
class Subscription
{
public:
	Subscription(const orb_metadata *meta, uint8_t instance = 0) : _meta(meta), _instance(instance) {}
	virtual ~Subscription() = default;
	bool updated();
	bool update(void *dst);
	bool copy(void *dst);
protected:
	const orb_metadata *_meta;
	uint8_t _instance;
};
} // namespace uORB
