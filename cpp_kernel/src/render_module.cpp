// Python bindings of the renderers: PreparedScene and its render on the CPU
// and on a Vulkan device.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <stdexcept>
#include <utility>

#include "fastlerp/integrator.h"
#include "fastlerp/light_api.h"
#include "fastlerp/materials.h"
#include "fastlerp/sampler.h"
#include "light_records.h"
#include "numpy_arrays.h"
#include "render.h"
#include "vulkan/vk_render.h"
#include "vulkan/vk_runtime.h"

namespace nb = nanobind;
using namespace fastlerp;

namespace {

template <typename T>
using In = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;

template <typename T>
std::vector<T> from_bytes(const In<uint8_t> &bytes, const char *what) {
  if (bytes.size() % sizeof(T) != 0)
    throw nb::value_error(
        (std::string(what) + ": byte length is not a multiple of " + std::to_string(sizeof(T)))
            .c_str());
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

struct PyScene {
  PreparedScene scene;
  uint64_t key = vk::unique_id();  // names its upload on Vulkan devices
  PyScene() = default;
  PyScene(const PyScene &) = delete;
  PyScene &operator=(const PyScene &) = delete;
  ~PyScene() { vk::release_resident(key); }
};

PyScene *make_scene(const In<float> &corners, const In<float> &normals, const In<uint32_t> &smooth,
                    const In<uint32_t> &tri_material, const In<uint8_t> &materials,
                    const In<uint8_t> &lights, const In<float> &uvs, const In<uint32_t> &has_uvs,
                    const In<uint8_t> &texture_refs, const In<uint8_t> &texture_images,
                    const In<uint32_t> &texels, const In<float> &measured, int threads) {
  size_t n = tri_material.size();
  if (corners.size() != 9 * n) throw nb::value_error("corners must hold 9 floats per triangle");
  if (smooth.size() != n) throw nb::value_error("smooth must hold one flag per triangle");
  if (normals.size() != 0 && normals.size() != 9 * n)
    throw nb::value_error("normals must hold 9 floats per triangle or none");
  if (uvs.size() != 0 && (uvs.size() != 6 * n || has_uvs.size() != n))
    throw nb::value_error("uvs must hold 6 floats and has_uvs one flag per triangle, or none");
  SceneInput in;
  in.corners = corners.data();
  in.normals = normals.size() ? normals.data() : nullptr;
  in.smooth = smooth.data();
  in.tri_material = tri_material.data();
  in.tri_count = n;
  in.uvs = uvs.size() ? uvs.data() : nullptr;
  in.has_uvs = uvs.size() ? has_uvs.data() : nullptr;
  in.texture_refs = from_bytes<TextureRef>(texture_refs, "texture_refs");
  in.texture_images = from_bytes<TextureImage>(texture_images, "texture_images");
  in.texels.assign(texels.data(), texels.data() + texels.size());
  in.measured.assign(measured.data(), measured.data() + measured.size());
  in.materials = from_bytes<Material>(materials, "materials");
  in.lights = from_bytes<Light>(lights, "lights");
  auto *out = new PyScene();
  try {
    nb::gil_scoped_release release;
    out->scene = prepare_scene(in, threads);
  } catch (const std::invalid_argument &e) {
    delete out;
    throw nb::value_error(e.what());
  }
  return out;
}

RenderSettings parse_settings(const In<uint8_t> &frame_bytes, uint32_t samples, int threads,
                              bool want_passes, double update_interval, double time_limit = 0.0,
                              float adaptive_threshold = 0.0f, uint32_t adaptive_min_samples = 0) {
  if (frame_bytes.size() != sizeof(FrameParams))
    throw nb::value_error("frame must be exactly sizeof(FrameParams) bytes");
  RenderSettings settings;
  std::memcpy(&settings.frame, frame_bytes.data(), sizeof(FrameParams));
  settings.samples = samples;
  settings.threads = threads;
  settings.want_passes = want_passes;
  settings.update_interval = update_interval;
  settings.time_limit = time_limit;
  settings.adaptive.threshold = adaptive_threshold;
  settings.adaptive.min_samples = adaptive_min_samples;
  if (!(time_limit >= 0.0) || !std::isfinite(time_limit))
    throw nb::value_error("time_limit must be a non-negative number of seconds");
  if (!(adaptive_threshold >= 0.0f) || !std::isfinite(adaptive_threshold))
    throw nb::value_error("adaptive_threshold must be non-negative and finite");
  const FrameParams &f = settings.frame;
  if (f.width == 0 || f.height == 0 || f.x1 > f.width || f.y1 > f.height || f.x0 >= f.x1 ||
      f.y0 >= f.y1)
    throw nb::value_error("frame: empty or out-of-range pixel window");
  if (f.sampler_kind != FL_SAMPLER_SOBOL && f.sampler_kind != FL_SAMPLER_RANDOM)
    throw nb::value_error("frame: unknown sampler");
  if (f.total_samples == 0) settings.frame.total_samples = f.first_sample + samples;  // unsplit
  if (f.total_samples > FL_SAMPLER_MAX_SAMPLES ||
      uint64_t(f.first_sample) + samples > f.total_samples)
    throw nb::value_error(
        "frame: first_sample + samples must lie within total_samples <= MAX_SAMPLES");
  return settings;
}

// The mean RGBA image of the accumulation, (H, W, 4).
nb::object mean_image(const Accumulation &acc) {
  size_t pixels = size_t(acc.width) * acc.height;
  std::vector<float> img(4 * pixels, 0.0f);
  for (size_t i = 0; i < pixels; ++i) {
    if (acc.count[i] == 0) continue;
    float inv = 1.0f / float(acc.count[i]);
    for (int c = 0; c < 4; ++c) img[4 * i + c] = acc.sum[4 * i + c] * inv;
  }
  return nb::cast(to_numpy(std::move(img), {acc.height, acc.width, 4}));
}

nb::dict result_dict(Accumulation &acc, const RenderStats &stats, bool want_passes) {
  nb::dict out;
  size_t H = acc.height, W = acc.width;
  out["sum"] = to_numpy(std::move(acc.sum), {H, W, 4});
  out["sum_sq"] = to_numpy(std::move(acc.sum_sq), {H, W, 3});
  out["shift"] = to_numpy(std::move(acc.shift), {H, W, 3});
  out["sum_dev"] = to_numpy(std::move(acc.sum_dev), {H, W, 3});
  out["sum_sq_dev"] = to_numpy(std::move(acc.sum_sq_dev), {H, W, 3});
  out["count"] = to_numpy(std::move(acc.count), {H, W});
  if (want_passes) {
    out["albedo_sum"] = to_numpy(std::move(acc.albedo), {H, W, 3});
    out["normal_sum"] = to_numpy(std::move(acc.normal), {H, W, 3});
    out["depth"] = to_numpy(std::move(acc.depth), {H, W});
  }
  out["rays"] = stats.rays;
  out["seconds"] = stats.seconds;
  out["samples_done"] = stats.samples_done;
  out["cancelled"] = stats.cancelled;
  out["time_limited"] = stats.time_limited;
  out["converged"] = stats.converged;
  return out;
}

nb::dict render(PyScene &self, const In<uint8_t> &frame_bytes, uint32_t samples, int threads,
                bool want_passes, double update_interval, double time_limit,
                float adaptive_threshold, uint32_t adaptive_min_samples, nb::object poll) {
  RenderSettings settings =
      parse_settings(frame_bytes, samples, threads, want_passes, update_interval, time_limit,
                     adaptive_threshold, adaptive_min_samples);
  Accumulation acc;
  double last_image = -1e30;
  auto poll_fn = [&](const RenderStats &st, bool pass_end) -> bool {
    nb::gil_scoped_acquire gil;
    nb::object image = nb::none();
    if (pass_end && st.seconds - last_image >= update_interval) {
      last_image = st.seconds;
      image = mean_image(acc);
    }
    if (poll.is_none()) return false;
    return nb::cast<bool>(poll(st.samples_done, st.rays, st.seconds, image));
  };
  RenderStats stats;
  {
    nb::gil_scoped_release release;
    stats = render_progressive(self.scene, settings, acc, poll_fn);
  }
  return result_dict(acc, stats, want_passes);
}

nb::dict render_vulkan(PyScene &self, uint32_t device, const In<uint8_t> &frame_bytes,
                       uint32_t samples, bool want_passes, double update_interval, double timeout_s,
                       bool want_images, double time_limit, float adaptive_threshold,
                       uint32_t adaptive_min_samples, nb::object poll) {
  RenderSettings settings = parse_settings(frame_bytes, samples, 0, want_passes, update_interval,
                                           time_limit, adaptive_threshold, adaptive_min_samples);
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s))
    throw nb::value_error("timeout_s must be positive and finite");
  Accumulation acc;
  auto poll_fn = [&](const RenderStats &st, bool image_ready) -> bool {
    nb::gil_scoped_acquire gil;
    nb::object image = image_ready ? mean_image(acc) : nb::none();
    if (poll.is_none()) return false;
    return nb::cast<bool>(poll(st.samples_done, st.rays, st.seconds, image));
  };
  RenderStats stats;
  {
    nb::gil_scoped_release release;
    stats = vk::render_on_device(device, self.scene, self.key, settings, timeout_s, want_images,
                                 acc, poll_fn);
  }
  return result_dict(acc, stats, want_passes);
}

// The queries of a light_records call, checked: whole LightQuery rows, and a
// light of the scene in each query of an op on one light.
std::vector<LightQuery> light_queries(const PreparedScene &s, uint32_t op,
                                      const In<uint8_t> &bytes) {
  check_light_op(op);
  std::vector<LightQuery> queries = from_bytes<LightQuery>(bytes, "queries");
  const bool one_light =
      op == FL_LIGHT_OP_SAMPLE_ONE || op == FL_LIGHT_OP_PICK_PMF || op == FL_LIGHT_OP_HIT_ONE;
  if (one_light)
    for (const LightQuery &q : queries)
      if (q.light >= s.lights.size())
        throw nb::value_error("queries: light must be the index of a light of the scene");
  return queries;
}

// light_record(op, q) on the CPU for each query (light_api.h).
std::vector<LightRecord> cpu_light_records(const PreparedScene &s, const FrameParams &frame,
                                           uint32_t op, const std::vector<LightQuery> &queries) {
  const KernelGlobals kg = kernel_globals(s, frame);
  std::vector<LightRecord> recs(queries.size());
  for (size_t i = 0; i < queries.size(); ++i) recs[i] = light_record(kg, op, queries[i]);
  return recs;
}

FrameParams light_frame(const PreparedScene &s, const In<uint8_t> &frame_bytes) {
  return scene_frame(s, parse_settings(frame_bytes, 1, 1, false, 0.0).frame);
}

// The records of op for the packed LightQuery rows `queries` under the
// frame's light_sampler (light_records.h's dict).
nb::dict light_records(PyScene &self, const In<uint8_t> &frame_bytes, uint32_t op,
                       const In<uint8_t> &queries) {
  const FrameParams frame = light_frame(self.scene, frame_bytes);
  std::vector<LightQuery> q = light_queries(self.scene, op, queries);
  std::vector<LightRecord> recs;
  {
    nb::gil_scoped_release release;
    recs = cpu_light_records(self.scene, frame, op, q);
  }
  return light_records_dict(op, recs);
}

// The same records from light_parity.comp on Vulkan device `device`.
nb::dict light_records_vulkan(PyScene &self, uint32_t device, const In<uint8_t> &frame_bytes,
                              uint32_t op, const In<uint8_t> &queries, double timeout_s) {
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s))
    throw nb::value_error("timeout_s must be positive and finite");
  const FrameParams frame = light_frame(self.scene, frame_bytes);
  std::vector<LightQuery> q = light_queries(self.scene, op, queries);
  std::vector<LightRecord> recs;
  {
    nb::gil_scoped_release release;
    recs = vk::light_records_on_device(device, self.scene, self.key, frame, op, q, timeout_s);
  }
  return light_records_dict(op, recs);
}

LightQuery point_query(const In<float> &x, const In<float> &n, size_t i) {
  LightQuery q{};
  q.x = vec3(x.data()[3 * i], x.data()[3 * i + 1], x.data()[3 * i + 2]);
  q.n = vec3(n.data()[3 * i], n.data()[3 * i + 1], n.data()[3 * i + 2]);
  return q;
}

// light_pick at shading points x[i] with normals n[i] and uniforms u[i] under
// the frame's light_sampler: the light drawn, its pmf, and light_pick_pmf of
// that light (what MIS computes when a BSDF ray finds it).
nb::dict light_picks(PyScene &self, const In<uint8_t> &frame_bytes, const In<float> &x,
                     const In<float> &n, const In<float> &u) {
  const FrameParams frame = light_frame(self.scene, frame_bytes);
  size_t count = u.size();
  if (x.size() != 3 * count || n.size() != 3 * count)
    throw nb::value_error("x and n must hold 3 floats per uniform");
  std::vector<LightQuery> queries(count);
  for (size_t i = 0; i < count; ++i) {
    queries[i] = point_query(x, n, i);
    queries[i].v.x = u.data()[i];
  }
  return light_records_dict(FL_LIGHT_OP_PICK,
                            cpu_light_records(self.scene, frame, FL_LIGHT_OP_PICK, queries));
}

// light_pick_pmf of every light at each shading point x[i] with normal n[i],
// (points, lights).
nb::ndarray<nb::numpy, float> light_pmfs(PyScene &self, const In<uint8_t> &frame_bytes,
                                         const In<float> &x, const In<float> &n) {
  const FrameParams frame = light_frame(self.scene, frame_bytes);
  size_t count = x.size() / 3;
  if (x.size() != 3 * count || n.size() != 3 * count)
    throw nb::value_error("x and n must hold 3 floats per point");
  size_t lights = self.scene.lights.size();
  std::vector<LightQuery> queries(count * lights);
  for (size_t i = 0; i < count; ++i) {
    for (size_t j = 0; j < lights; ++j) {
      queries[i * lights + j] = point_query(x, n, i);
      queries[i * lights + j].light = uint32_t(j);
    }
  }
  std::vector<LightRecord> recs =
      cpu_light_records(self.scene, frame, FL_LIGHT_OP_PICK_PMF, queries);
  std::vector<float> out(recs.size());
  for (size_t k = 0; k < recs.size(); ++k) out[k] = recs[k].pmf;
  return to_numpy(std::move(out), {count, lights});
}

}  // namespace

void bind_render(nb::module_ &m) {
  nb::class_<PyScene>(m, "PreparedScene")
      .def_prop_ro("triangle_count", [](const PyScene &s) { return s.scene.tri_material.size(); })
      .def_prop_ro("dropped_degenerate",
                   [](const PyScene &s) { return s.scene.dropped_degenerate; })
      .def_prop_ro("dropped_non_finite",
                   [](const PyScene &s) { return s.scene.dropped_non_finite; })
      .def_prop_ro("light_count", [](const PyScene &s) { return s.scene.lights.size(); })
      .def_prop_ro("light_tree_nodes", [](const PyScene &s) { return s.scene.light_tree_nodes; })
      .def_prop_ro("light_tree_depth", [](const PyScene &s) { return s.scene.light_tree_depth; })
      .def_prop_ro("bvh_nodes", [](const PyScene &s) { return s.scene.nodes.size(); })
      .def_prop_ro("bvh_depth", [](const PyScene &s) { return s.scene.bvh_depth; })
      .def_prop_ro("texture_bytes",
                   [](const PyScene &s) {
                     return s.scene.texels.size() * sizeof(uint32_t) +
                            s.scene.texture_images.size() * sizeof(TextureImage) +
                            s.scene.texture_refs.size() * sizeof(TextureRef);
                   })
      .def_prop_ro("measured_bytes",
                   [](const PyScene &s) { return s.scene.measured.size() * sizeof(float); })
      .def_prop_ro("build_seconds", [](const PyScene &s) { return s.scene.build_seconds; })
      .def("light_pmfs", &light_pmfs, nb::arg("frame"), nb::arg("x"), nb::arg("n"))
      .def("light_picks", &light_picks, nb::arg("frame"), nb::arg("x"), nb::arg("n"), nb::arg("u"))
      .def("light_records", &light_records, nb::arg("frame"), nb::arg("op"), nb::arg("queries"))
      .def("light_records_vulkan", &light_records_vulkan, nb::arg("device"), nb::arg("frame"),
           nb::arg("op"), nb::arg("queries"), nb::arg("timeout_s"))
      .def("render", &render, nb::arg("frame"), nb::arg("samples"), nb::arg("threads"),
           nb::arg("want_passes"), nb::arg("update_interval"), nb::arg("time_limit"),
           nb::arg("adaptive_threshold"), nb::arg("adaptive_min_samples"), nb::arg("poll").none())
      .def("render_vulkan", &render_vulkan, nb::arg("device"), nb::arg("frame"), nb::arg("samples"),
           nb::arg("want_passes"), nb::arg("update_interval"), nb::arg("timeout_s"),
           nb::arg("want_images"), nb::arg("time_limit"), nb::arg("adaptive_threshold"),
           nb::arg("adaptive_min_samples"), nb::arg("poll").none());
  m.def("prepare_scene", &make_scene, nb::arg("corners"), nb::arg("normals"), nb::arg("smooth"),
        nb::arg("tri_material"), nb::arg("materials"), nb::arg("lights"), nb::arg("uvs"),
        nb::arg("has_uvs"), nb::arg("texture_refs"), nb::arg("texture_images"), nb::arg("texels"),
        nb::arg("measured"), nb::arg("threads"), nb::rv_policy::take_ownership);
  // layout.h's shared structs: {name: (size, [(field, offset, kind, count)])},
  // the source of the Python packing's dtypes (fastlerp_kernel/layout.py).
  m.def("layouts", [] {
    nb::dict out;
    for (const StructInfo &s : kSharedStructs) {
      nb::list fields;
      for (size_t i = 0; i < s.field_count; ++i) {
        const FieldInfo &f = s.fields[i];
        fields.append(nb::make_tuple(f.name, f.offset, nb::str(&f.kind, 1), f.count));
      }
      out[s.name] = nb::make_tuple(s.size, fields);
    }
    return out;
  });
  // materials.h's registry: {name: FL_MATERIAL_* id}.
  nb::dict kinds;
#define FL_BIND_MATERIAL_KIND(id, name) kinds[#name] = id;
  FL_MATERIAL_KINDS(FL_BIND_MATERIAL_KIND)
#undef FL_BIND_MATERIAL_KIND
  m.attr("MATERIAL_KINDS") = kinds;
  // ggx_tables.h's words, which the packing puts at the head of the texel pool.
  nb::list ggx;
  for (float v : fl_ggx_tables) ggx.append(v);
  m.attr("GGX_TABLES") = ggx;
  m.attr("MAX_SAMPLES") = FL_SAMPLER_MAX_SAMPLES;
  m.attr("MAX_BOUNCES") = FL_SAMPLER_MAX_BOUNCES;
  m.attr("SAMPLERS") = nb::make_tuple("sobol", "random");  // index = FL_SAMPLER_*
  m.attr("MAX_SAMPLE_RADIANCE") = FL_MAX_SAMPLE_RADIANCE;
  // light_api.h's ops and query flags, layout.h's light types.
  auto tags = [](std::initializer_list<std::pair<const char *, uint32_t>> entries) {
    nb::dict d;
    for (const auto &e : entries) d[e.first] = e.second;
    return d;
  };
  m.attr("LIGHT_OPS") = tags({{"sample", FL_LIGHT_OP_SAMPLE},
                              {"sample_one", FL_LIGHT_OP_SAMPLE_ONE},
                              {"pick", FL_LIGHT_OP_PICK},
                              {"pick_pmf", FL_LIGHT_OP_PICK_PMF},
                              {"hit_one", FL_LIGHT_OP_HIT_ONE},
                              {"intersect", FL_LIGHT_OP_INTERSECT},
                              {"background", FL_LIGHT_OP_BACKGROUND}});
  m.attr("LIGHT_QUERY_MIS") = FL_LIGHT_QUERY_MIS;
  m.attr("LIGHT_QUERY_CAMERA") = FL_LIGHT_QUERY_CAMERA;
  m.attr("LIGHT_TYPES") = tags({{"point", FL_LIGHT_POINT},
                                {"sun", FL_LIGHT_SUN},
                                {"area", FL_LIGHT_AREA},
                                {"triangle", FL_LIGHT_TRIANGLE},
                                {"world", FL_LIGHT_WORLD},
                                {"env", FL_LIGHT_ENV}});
}
