// Python bindings of the per-type light functions (include/fastlerp/light/),
// for the light unit tests: samples from shading points, and what rays see.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstring>
#include <vector>

#include "fastlerp/light_api.h"
#include "light_records.h"

namespace nb = nanobind;
using namespace fastlerp;

namespace {

using Bytes = nb::ndarray<const uint8_t, nb::c_contig, nb::device::cpu>;
using Rows3 = nb::ndarray<const float, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using Rows2 = nb::ndarray<const float, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;
using Tri = nb::ndarray<const float, nb::shape<9>, nb::c_contig, nb::device::cpu>;

Light light_of(const Bytes &bytes) {
  if (bytes.size() != sizeof(Light)) throw nb::value_error("light must be one packed Light");
  Light l;
  std::memcpy(&l, bytes.data(), sizeof l);
  return l;
}

TriVerts tri_of(const Tri &c) {
  return TriVerts{vec4(c(0), c(1), c(2), 0.0f), vec4(c(3), c(4), c(5), 0.0f),
                  vec4(c(6), c(7), c(8), 0.0f)};
}

vec3 row(const Rows3 &a, size_t i) { return vec3(a(i, 0), a(i, 1), a(i, 2)); }

// light_sample_type of light l from x[i] with uniforms u[i]: the records of
// FL_LIGHT_OP_SAMPLE_ONE (light_records.h).
nb::dict sample_records(const Bytes &light, const Tri &tri, const Rows3 &x, const Rows2 &u) {
  Light l = light_of(light);
  TriVerts tv = tri_of(tri);
  size_t n = x.shape(0);
  if (u.shape(0) != n) throw nb::value_error("x and u must have as many rows");
  std::vector<LightRecord> recs(n);
  for (size_t i = 0; i < n; ++i)
    recs[i] = light_record_set_sample(light_record_none(),
                                      light_sample_type(l, tv, row(x, i), vec2(u(i, 0), u(i, 1))));
  return light_records_dict(FL_LIGHT_OP_SAMPLE_ONE, recs);
}

// What the ray org[i] + t dir[i] sees of light l (light_hit_one_type): the
// records of FL_LIGHT_OP_HIT_ONE, t (< 0: missed), the sampling pdf of that
// direction and the radiance.
nb::dict hit_records(const Bytes &light, const Tri &tri, const Rows3 &org, const Rows3 &dir) {
  Light l = light_of(light);
  TriVerts tv = tri_of(tri);
  size_t n = org.shape(0);
  if (dir.shape(0) != n) throw nb::value_error("org and dir must have as many rows");
  std::vector<LightRecord> recs(n);
  for (size_t i = 0; i < n; ++i)
    recs[i] = light_record_set_hit(light_record_none(),
                                   light_hit_one_type(l, tv, row(org, i), row(dir, i)));
  return light_records_dict(FL_LIGHT_OP_HIT_ONE, recs);
}

}  // namespace

void bind_lights(nb::module_ &m) {
  m.def("light_sample_records", &sample_records, nb::arg("light"), nb::arg("triangle"),
        nb::arg("x"), nb::arg("u"),
        "light_sample_type of one packed light from each row of x with uniforms u.");
  m.def("light_hit_records", &hit_records, nb::arg("light"), nb::arg("triangle"), nb::arg("org"),
        nb::arg("dir"), "What each ray sees of one packed light: t, pdf, radiance.");
  m.def("light_power", [](const Bytes &light, const Tri &tri) {
    return light_power(light_of(light), tri_of(tri));
  });
}
