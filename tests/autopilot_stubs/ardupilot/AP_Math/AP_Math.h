// stub of ardupilot libraries/AP_Math/vector3.h (Vector3f: x, y, z; + and -)
#pragma once
class Vector3f
{
public:
    float x, y, z;
    constexpr Vector3f() : x(0), y(0), z(0) {}
    constexpr Vector3f(float x0, float y0, float z0) : x(x0), y(y0), z(z0) {}
    Vector3f operator+(const Vector3f &v) const { return Vector3f(x + v.x, y + v.y, z + v.z); }
    Vector3f operator-(const Vector3f &v) const { return Vector3f(x - v.x, y - v.y, z - v.z); }
};
