// stub of ardupilot libraries/AP_Param/AP_Param.h: GroupInfo tables (AP_GROUPINFO, AP_GROUPEND),
// AP_Float / AP_Int8 (convert to their value), setup_object_defaults
#pragma once
#include <stddef.h>
#include <stdint.h>
class AP_Param
{
public:
    struct GroupInfo {
        const char *name;
        ptrdiff_t offset;
        uint8_t idx;
        float def_value;
        uint8_t type;  // the stub's AP_CLASSTYPE: 0 int8, 1 float
    };
    static void setup_object_defaults(const void *object_pointer, const struct GroupInfo *group_info);
};
template<typename T>
class AP_ParamT
{
public:
    static constexpr uint8_t vtype = sizeof(T) == 1 ? 0 : 1;
    operator T() const { return _value; }
    T get() const { return _value; }
    void set(T v) { _value = v; }
private:
    T _value{};
};
typedef AP_ParamT<float> AP_Float;
typedef AP_ParamT<int8_t> AP_Int8;
// the member's offset as AP_Param computes it (AP_VAROFFSET: an address from a non-null base, so
// that a class that is not standard-layout, as every backend is, needs no offsetof)
#define AP_VAROFFSET(type, element) (((ptrdiff_t)(&((const type *)1)->element)) - 1)
#define AP_CLASSTYPE(clazz, element) decltype(static_cast<clazz *>(nullptr)->element)::vtype
#define AP_GROUPINFO(name, idx, clazz, element, def) \
    { name, AP_VAROFFSET(clazz, element), idx, static_cast<float>(def), AP_CLASSTYPE(clazz, element) }
#define AP_GROUPEND { "", 0, 0xFF, 0, 0 }
