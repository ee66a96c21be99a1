/* Fast Lerp shared-code prelude: compiled by C++17 and by GLSL 4.60.
 *
 * Everything under include/fastlerp/ is written in the common subset of the
 * two languages, as Cycles' ccl_device kernels and vk_mini_path_tracer's
 * common.h are:
 *   - POD structs, assigned field by field (no constructors, no aggregates);
 *   - free functions qualified with FL_FN that take values and return values
 *     (no pointers, references, out/inout parameters, templates or std::);
 *   - constants as #define with an `f` suffix, so C++ never widens to double;
 *   - no swizzles and no recursion; arrays only as fixed-size locals (the BVH
 *     traversal stack of intersect.h), never as parameters or return values.
 * In C++ the shared code lives in namespace fastlerp; this header supplies the
 * GLSL vector types and built-ins it uses. In GLSL they are native.
 */
#ifndef FASTLERP_COMMON_H
#define FASTLERP_COMMON_H

#ifdef __cplusplus

#include <cmath>
#include <cstdint>
#include <cstring>

#define FL_FN inline
#define FL_NAMESPACE_BEGIN namespace fastlerp {
#define FL_NAMESPACE_END }

namespace fastlerp {

typedef uint32_t uint;

using std::abs;
using std::acos;
using std::asin;
using std::atan2;
using std::cos;
using std::exp;
using std::floor;
using std::log;
using std::pow;
using std::sin;
using std::sqrt;

/* GLSL's two-argument atan is atan2. */
inline float atan(float y, float x) { return std::atan2(y, x); }
inline float min(float a, float b) { return a < b ? a : b; }
inline float max(float a, float b) { return a > b ? a : b; }
inline float clamp(float x, float lo, float hi) { return min(max(x, lo), hi); }
inline float inversesqrt(float x) { return 1.0f / std::sqrt(x); }
inline uint min(uint a, uint b) { return a < b ? a : b; }
inline int min(int a, int b) { return a < b ? a : b; }
inline int max(int a, int b) { return a > b ? a : b; }
inline uint max(uint a, uint b) { return a > b ? a : b; }

struct vec2 {
  float x, y;
  vec2() = default;
  vec2(float a, float b) : x(a), y(b) {}
};

struct vec3 {
  float x, y, z;
  vec3() = default;
  explicit vec3(float a) : x(a), y(a), z(a) {}
  vec3(float a, float b, float c) : x(a), y(b), z(c) {}
  float operator[](int k) const { return (&x)[k]; } /* GLSL's v[k] (as GLM) */
};

struct vec4 {
  float x, y, z, w;
  vec4() = default;
  explicit vec4(float a) : x(a), y(a), z(a), w(a) {}
  vec4(float a, float b, float c, float d) : x(a), y(b), z(c), w(d) {}
  vec4(vec3 v, float d) : x(v.x), y(v.y), z(v.z), w(d) {}
  float operator[](int k) const { return (&x)[k]; }
};

struct uvec4 {
  uint x, y, z, w;
  uvec4() = default;
  explicit uvec4(uint a) : x(a), y(a), z(a), w(a) {}
  uvec4(uint a, uint b, uint c, uint d) : x(a), y(b), z(c), w(d) {}
};

inline vec3 operator+(vec3 a, vec3 b) { return vec3(a.x + b.x, a.y + b.y, a.z + b.z); }
inline vec3 operator-(vec3 a, vec3 b) { return vec3(a.x - b.x, a.y - b.y, a.z - b.z); }
inline vec3 operator*(vec3 a, vec3 b) { return vec3(a.x * b.x, a.y * b.y, a.z * b.z); }
inline vec3 operator/(vec3 a, vec3 b) { return vec3(a.x / b.x, a.y / b.y, a.z / b.z); }
inline vec3 operator*(vec3 a, float s) { return vec3(a.x * s, a.y * s, a.z * s); }
inline vec3 operator*(float s, vec3 a) { return vec3(a.x * s, a.y * s, a.z * s); }
inline vec3 operator/(vec3 a, float s) { return vec3(a.x / s, a.y / s, a.z / s); }
inline vec3 operator-(vec3 a) { return vec3(-a.x, -a.y, -a.z); }
inline vec3 &operator+=(vec3 &a, vec3 b) { return a = a + b; }
inline vec3 &operator-=(vec3 &a, vec3 b) { return a = a - b; }
inline vec3 &operator*=(vec3 &a, vec3 b) { return a = a * b; }
inline vec3 &operator*=(vec3 &a, float s) { return a = a * s; }
inline vec3 &operator/=(vec3 &a, float s) { return a = a / s; }

inline vec2 operator+(vec2 a, vec2 b) { return vec2(a.x + b.x, a.y + b.y); }
inline vec2 operator*(vec2 a, float s) { return vec2(a.x * s, a.y * s); }
inline vec4 operator+(vec4 a, vec4 b) { return vec4(a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w); }
inline vec4 operator*(vec4 a, float s) { return vec4(a.x * s, a.y * s, a.z * s, a.w * s); }

inline uvec4 operator+(uvec4 a, uvec4 b) {
  return uvec4(a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w);
}
inline uvec4 operator*(uvec4 a, uint s) { return uvec4(a.x * s, a.y * s, a.z * s, a.w * s); }
inline uvec4 operator+(uvec4 a, uint s) { return uvec4(a.x + s, a.y + s, a.z + s, a.w + s); }
inline uvec4 operator^(uvec4 a, uvec4 b) {
  return uvec4(a.x ^ b.x, a.y ^ b.y, a.z ^ b.z, a.w ^ b.w);
}
inline uvec4 operator>>(uvec4 a, uint n) { return uvec4(a.x >> n, a.y >> n, a.z >> n, a.w >> n); }

inline float dot(vec4 a, vec4 b) { return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w; }
inline vec4 mix(vec4 a, vec4 b, float t) { return a * (1.0f - t) + b * t; }
inline float uintBitsToFloat(uint u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}
/* GLSL's unpackUnorm4x8: bytes from least significant, each / 255. */
inline vec4 unpackUnorm4x8(uint u) {
  return vec4(float(u & 255u), float((u >> 8) & 255u), float((u >> 16) & 255u), float(u >> 24)) *
         (1.0f / 255.0f);
}
inline float dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline vec3 cross(vec3 a, vec3 b) {
  return vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
inline float length(vec3 a) { return std::sqrt(dot(a, a)); }
inline vec3 normalize(vec3 a) { return a * (1.0f / length(a)); }
inline vec3 min(vec3 a, vec3 b) { return vec3(min(a.x, b.x), min(a.y, b.y), min(a.z, b.z)); }
inline vec3 max(vec3 a, vec3 b) { return vec3(max(a.x, b.x), max(a.y, b.y), max(a.z, b.z)); }
inline vec3 abs(vec3 a) { return vec3(std::abs(a.x), std::abs(a.y), std::abs(a.z)); }
inline float mix(float a, float b, float t) { return a + (b - a) * t; }
inline vec3 mix(vec3 a, vec3 b, float t) { return a * (1.0f - t) + b * t; }

}  // namespace fastlerp

#else /* GLSL */

#define FL_FN
#define FL_NAMESPACE_BEGIN
#define FL_NAMESPACE_END

#endif

#define FL_PI 3.14159265358979323846f
#define FL_INV_PI 0.31830988618379067154f
#define FL_TWO_PI 6.28318530717958647692f
#define FL_HALF_PI 1.57079632679489661923f
#define FL_FLT_MAX 3.402823466e+38f

FL_NAMESPACE_BEGIN

/* The xyz of a vec4 (the corners and normals of layout.h's triangle structs). */
FL_FN vec3 fl_xyz(vec4 v) { return vec3(v.x, v.y, v.z); }

/* Point of the unit disk, uniform in area: the polar map (r = sqrt(u1),
 * phi = 2 pi u2); area density 1 / pi. */
FL_FN vec2 fl_sample_disk(float u1, float u2) {
  float r = sqrt(u1);
  float phi = FL_TWO_PI * u2;
  return vec2(r * cos(phi), r * sin(phi));
}

FL_NAMESPACE_END

/* asin to float precision in both languages. GLSL's built-in asin may err by
 * 4096 ulp (Vulkan's precision table) and Mesa's errs by ~1e-4, enough to move
 * the fold of bsdf_lerp_pdf; C++ keeps std::asin. The GLSL body is fdlibm's
 * asinf rational approximation, |error| < 3 ulp on [-1, 1]. */
#ifdef __cplusplus
namespace fastlerp {
inline float fl_asin(float x) { return std::asin(x); }
}  // namespace fastlerp
#else
float fl_asin_rational(float z) {
  float p = z * (1.6666586697e-01f + z * (-4.2743422091e-02f + z * -8.6563630030e-03f));
  return p / (1.0f + z * -7.0662963390e-01f);
}
float fl_asin(float x) {
  float ax = abs(x);
  float r = ax + ax * fl_asin_rational(ax * ax);
  if (ax >= 0.5f) {
    float z = 0.5f * (1.0f - ax);
    float s = sqrt(z);
    r = FL_HALF_PI - 2.0f * (s + s * fl_asin_rational(z));
  }
  return x < 0.0f ? -r : r;
}
#endif

#endif /* FASTLERP_COMMON_H */
