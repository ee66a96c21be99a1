// Python bindings of the shared sampling headers (fastlerp_kernel._core).
// Arguments arrive validated by fastlerp_kernel/__init__.py; the checks here
// only keep a direct caller of _core from crashing the interpreter.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <chrono>
#include <cstdint>
#include <stdexcept>

#include "fastlerp/bsdf.h"
#include "fastlerp/rng.h"
#include "fastlerp/sampler.h"
#include "fastlerp/sampling_api.h"
#include "numpy_arrays.h"

namespace nb = nanobind;
using namespace fastlerp;

namespace {

using Vec3In = nb::ndarray<const float, nb::shape<3>, nb::c_contig, nb::device::cpu>;
using DirsIn = nb::ndarray<const float, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
vec3 to_vec3(const Vec3In &v) { return vec3(v(0), v(1), v(2)); }

void check_count(int64_t count) {
  if (count <= 0) throw nb::value_error("count must be positive");
}

vec4 uniforms_for(uint64_t seed, uint32_t index, uint32_t block) {
  return rng_uniform4(index, block, uint32_t(seed), uint32_t(seed >> 32));
}

// Every field of `count` samples: (wi (count, 3), pdf, weight, flags).
nb::tuple sample_records(uint32_t lobe, const Vec3In &wo_in, float param, int64_t count,
                         uint64_t seed) {
  check_lobe(lobe);
  check_count(count);
  vec3 wo = to_vec3(wo_in);
  SampleArrays out{size_t(count)};
  {
    nb::gil_scoped_release release;
    for (int64_t i = 0; i < count; ++i)
      out.set(size_t(i), lobe_sample(lobe, wo, param, uniforms_for(seed, uint32_t(i), 0u)));
  }
  return std::move(out).to_tuple();
}

// Samples per second of the lobe alone, in this thread: no arrays are
// written, the directions are folded into a checksum the compiler must keep.
nb::tuple time_sampler(uint32_t lobe, const Vec3In &wo_in, float param, int64_t count,
                       uint64_t seed) {
  check_lobe(lobe);
  check_count(count);
  vec3 wo = to_vec3(wo_in);
  double checksum = 0.0;
  double seconds;
  {
    nb::gil_scoped_release release;
    auto t0 = std::chrono::steady_clock::now();
    float acc = 0.0f;
    for (int64_t i = 0; i < count; ++i) {
      BsdfSample bs = lobe_sample(lobe, wo, param, uniforms_for(seed, uint32_t(i), 0u));
      acc += bs.wi.x + bs.wi.y + bs.wi.z + bs.weight;
    }
    auto t1 = std::chrono::steady_clock::now();
    seconds = std::chrono::duration<double>(t1 - t0).count();
    checksum = acc;
  }
  return nb::make_tuple(seconds, checksum);
}

template <typename F>
nb::ndarray<nb::numpy, float> per_direction(const DirsIn &dirs, F &&f) {
  size_t n = dirs.shape(0);
  std::vector<float> out(n);
  const float *d = dirs.data();
  {
    nb::gil_scoped_release release;
    for (size_t i = 0; i < n; ++i) out[i] = f(vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]));
  }
  return to_numpy(std::move(out), {n});
}

nb::ndarray<nb::numpy, uint32_t> hash_words(int64_t count, uint32_t block, uint64_t seed) {
  check_count(count);
  std::vector<uint32_t> out(size_t(count) * 4);
  for (int64_t i = 0; i < count; ++i) {
    uvec4 h = rng_pcg4d(uvec4(uint32_t(i), block, uint32_t(seed), uint32_t(seed >> 32)));
    out[4 * i + 0] = h.x;
    out[4 * i + 1] = h.y;
    out[4 * i + 2] = h.z;
    out[4 * i + 3] = h.w;
  }
  return to_numpy(std::move(out), {size_t(count), size_t(4)});
}

// sampler.h's uniforms of group `group` of samples 0 <= i < count of `pixel`
// in a render of `sample_total` samples: (count, 4).
nb::ndarray<nb::numpy, float> sampler_uniforms(uint32_t kind, uint32_t pixel, int64_t count,
                                               uint32_t group, uint64_t seed,
                                               uint32_t sample_total) {
  check_count(count);
  if (kind != FL_SAMPLER_SOBOL && kind != FL_SAMPLER_RANDOM)
    throw nb::value_error("sampler must be 0 (sobol) or 1 (random)");
  std::vector<float> out(size_t(count) * 4);
  uint32_t mask = sobol_index_mask(sample_total);
  {
    nb::gil_scoped_release release;
    for (int64_t i = 0; i < count; ++i) {
      Sampler s =
          sampler_make(kind, pixel, uint32_t(i), uint32_t(seed), uint32_t(seed >> 32), mask);
      vec4 u = sampler_group(s, group);
      out[4 * i + 0] = u.x, out[4 * i + 1] = u.y, out[4 * i + 2] = u.z, out[4 * i + 3] = u.w;
    }
  }
  return to_numpy(std::move(out), {size_t(count), size_t(4)});
}

// The unscrambled Sobol points 0 <= i < count (below 2^FL_SOBOL_BITS), dimensions
// 0 .. FL_SOBOL_DIMS - 1, as integers (value * 2^32): the generator matrices' check
// against a reference.
nb::ndarray<nb::numpy, uint32_t> sobol_points(int64_t count) {
  check_count(count);
  if (count > (int64_t(1) << FL_SOBOL_BITS))
    throw nb::value_error("count must lie in [1, 2^21] (the Sobol table's index bits)");
  std::vector<uint32_t> out(size_t(count) * FL_SOBOL_DIMS);
  for (int64_t i = 0; i < count; ++i) {
    for (uint32_t d = 0; d < FL_SOBOL_DIMS; d += 4) {
      uvec4 r = sobol_reversed4(uint32_t(i), uvec4(d, d + 1, d + 2, d + 3));
      uint32_t *o = &out[size_t(i) * FL_SOBOL_DIMS + d];
      o[0] = fl_reverse_bits(r.x), o[1] = fl_reverse_bits(r.y);
      o[2] = fl_reverse_bits(r.z), o[3] = fl_reverse_bits(r.w);
    }
  }
  return to_numpy(std::move(out), {size_t(count), size_t(FL_SOBOL_DIMS)});
}

}  // namespace

void bind_render(nb::module_ &m);
void bind_vulkan(nb::module_ &m);
void bind_lights(nb::module_ &m);
void bind_measured(nb::module_ &m);

NB_MODULE(_core, m) {
  m.doc() = "Fast Lerp kernel: shared sampling functions (see fastlerp_kernel).";
  m.attr("LOBE_LERP") = FL_LOBE_LERP;  // the lobe tags of sampling_api.h
  m.attr("LOBE_GGX") = FL_LOBE_GGX;
  m.def("sample_records", &sample_records, nb::arg("lobe"), nb::arg("wo"), nb::arg("param"),
        nb::arg("count"), nb::arg("seed"));
  m.def("time_sampler", &time_sampler, nb::arg("lobe"), nb::arg("wo"), nb::arg("param"),
        nb::arg("count"), nb::arg("seed"));
  m.def(
      "lerp_pdf",
      [](const Vec3In &wo, float s, const DirsIn &dirs) {
        vec3 o = to_vec3(wo);
        return per_direction(dirs, [&](vec3 d) { return bsdf_lerp_pdf(o, d, s); });
      },
      nb::arg("wo"), nb::arg("s"), nb::arg("dirs"));
  m.def(
      "ggx_pdf",
      [](const Vec3In &wo, float alpha, const DirsIn &dirs) {
        vec3 o = to_vec3(wo);
        return per_direction(dirs, [&](vec3 d) { return bsdf_ggx_pdf(o, d, alpha); });
      },
      nb::arg("wo"), nb::arg("alpha"), nb::arg("dirs"));
  m.def(
      "ggx_eval",
      [](const Vec3In &wo, float alpha, const DirsIn &dirs) {
        vec3 o = to_vec3(wo);
        return per_direction(dirs, [&](vec3 d) { return bsdf_ggx_eval(o, d, alpha); });
      },
      nb::arg("wo"), nb::arg("alpha"), nb::arg("dirs"));
  m.def("hash_words", &hash_words, nb::arg("count"), nb::arg("block"), nb::arg("seed"));
  m.def("sampler_uniforms", &sampler_uniforms, nb::arg("sampler"), nb::arg("pixel"),
        nb::arg("count"), nb::arg("group"), nb::arg("seed"), nb::arg("sample_total"));
  m.def("sobol_points", &sobol_points, nb::arg("count"));
  bind_render(m);
  bind_lights(m);
  bind_measured(m);
  bind_vulkan(m);
}
