/* stub of PX4 platforms/common/uORB/Publication.hpp */
#pragma once
#include <uORB/uORB.h>
namespace uORB
{
template<typename T>
class Publication
{
public:
	explicit Publication(const orb_metadata *meta) : _meta(meta) {}
	bool publish(const T &data);
private:
	const orb_metadata *_meta;
};
} // namespace uORB
