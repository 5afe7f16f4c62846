/* stub of PX4 platforms/common/include/px4_platform_common/module_params.h: ModuleParams,
 * Param{Float,Int,Bool}<px4::params::NAME> and DEFINE_PARAMETERS((Type) member, ...) */
#pragma once
#include <stdint.h>
#include "px4_params_generated.hpp"

class ModuleParams
{
public:
	explicit ModuleParams(ModuleParams *parent) { (void)parent; }
	virtual ~ModuleParams() = default;
	ModuleParams(const ModuleParams &) = delete;
	ModuleParams &operator=(const ModuleParams &) = delete;
protected:
	void updateParams() { updateParamsImpl(); }
	virtual void updateParamsImpl() {}
};

template<px4::params p> class ParamFloat
{
public:
	float get() const { return _val; }
	bool update() { return true; }
private:
	float _val{0.f};
};
template<px4::params p> class ParamInt
{
public:
	int32_t get() const { return _val; }
	bool update() { return true; }
private:
	int32_t _val{0};
};
template<px4::params p> class ParamBool
{
public:
	bool get() const { return _val; }
	bool update() { return true; }
private:
	bool _val{false};
};

/* DEFINE_PARAMETERS((ParamFloat<px4::params::X>) _param_x, ...): one member per argument */
#define PX4_STUB_STRIP(...) __VA_ARGS__
#define PX4_STUB_MEMBER(x) PX4_STUB_STRIP x;
#define PX4_STUB_N(_1, _2, _3, _4, _5, _6, _7, _8, N, ...) N
#define PX4_STUB_1(a) PX4_STUB_MEMBER(a)
#define PX4_STUB_2(a, ...) PX4_STUB_MEMBER(a) PX4_STUB_1(__VA_ARGS__)
#define PX4_STUB_3(a, ...) PX4_STUB_MEMBER(a) PX4_STUB_2(__VA_ARGS__)
#define PX4_STUB_4(a, ...) PX4_STUB_MEMBER(a) PX4_STUB_3(__VA_ARGS__)
#define PX4_STUB_5(a, ...) PX4_STUB_MEMBER(a) PX4_STUB_4(__VA_ARGS__)
#define PX4_STUB_6(a, ...) PX4_STUB_MEMBER(a) PX4_STUB_5(__VA_ARGS__)
#define PX4_STUB_7(a, ...) PX4_STUB_MEMBER(a) PX4_STUB_6(__VA_ARGS__)
#define PX4_STUB_8(a, ...) PX4_STUB_MEMBER(a) PX4_STUB_7(__VA_ARGS__)
#define PX4_STUB_CAT(a, b) a##b
#define PX4_STUB_SEL(n) PX4_STUB_CAT(PX4_STUB_, n)
#define DEFINE_PARAMETERS(...) \
	PX4_STUB_SEL(PX4_STUB_N(__VA_ARGS__, 8, 7, 6, 5, 4, 3, 2, 1))(__VA_ARGS__)
