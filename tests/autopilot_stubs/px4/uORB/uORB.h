/* stub of PX4 platforms/common/uORB/uORB.h: orb_metadata and ORB_ID(name) */
#pragma once
#include <stdint.h>
struct orb_metadata {
	const char *o_name;
	uint16_t o_size;
};
typedef const struct orb_metadata *orb_id_t;
#define ORB_ID(_name) &__orb_##_name
#define ORB_DECLARE(_name) extern "C" const struct orb_metadata __orb_##_name
