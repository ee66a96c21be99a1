// The CPU backend: a prepared scene (BVH, buffers, light CDF) and the
// progressive, multi-threaded renderer over the shared path tracer.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fastlerp/layout.h"

namespace fastlerp {

// Triangles, materials and analytic lights as the Python layer packs them.
struct SceneInput {
  const float *corners = nullptr;    // 9 per triangle, world space
  const float *normals = nullptr;    // 9 per triangle (per corner), or null
  const uint32_t *smooth = nullptr;  // 1 per triangle: use the normals
  const uint32_t *tri_material = nullptr;
  const float *uvs = nullptr;         // 6 per triangle (per corner), or null
  const uint32_t *has_uvs = nullptr;  // 1 per triangle: use the uvs
  size_t tri_count = 0;
  std::vector<Material> materials;
  std::vector<TextureRef> texture_refs;
  std::vector<TextureImage> texture_images;
  std::vector<uint32_t> texels;
  std::vector<float> measured;  // measured BRDFs' blocks (measured.h)
  std::vector<Light> lights;    // analytic lights, world, suns (any order)
};

struct PreparedScene {
  std::vector<BvhNode> nodes;
  std::vector<TriVerts> tri_verts;
  std::vector<TriNormals> tri_normals;
  std::vector<uint32_t> tri_material;
  std::vector<Material> materials;
  std::vector<Light> lights;
  std::vector<float> light_cdf;           // power CDF over lights (lights.h)
  std::vector<LightTreeNode> light_tree;  // light/tree.h
  std::vector<uint32_t> tri_light;        // per triangle: its light or FL_NO_LIGHT
  std::vector<TriUVs> tri_uvs;
  std::vector<TextureRef> texture_refs;
  std::vector<TextureImage> texture_images;
  std::vector<uint32_t> texels;
  std::vector<float> measured;  // measured.h's pool
  float light_total = 0.0f;
  uint32_t infinite_light_count = 0;  // lights [0, n): suns, the world
  uint32_t analytic_light_count = 0;  // lights before the emissive triangles
  uint32_t light_tree_nodes = 0;      // 0: no bounded light
  int light_tree_depth = 0;
  size_t dropped_degenerate = 0;
  size_t dropped_non_finite = 0;  // triangles with a NaN or infinite corner
  int bvh_depth = 0;
  double build_seconds = 0.0;
};

// Builds the scene; throws std::invalid_argument naming a bad input.
PreparedScene prepare_scene(const SceneInput &in, int threads);

// `frame` with the scene's light fields (light_count, light_total,
// analytic_light_count) and the Sobol index mask of its total_samples filled
// in, as every backend renders it.
FrameParams scene_frame(const PreparedScene &scene, const FrameParams &frame);

// The shared kernel's view of `scene` with `frame` (from scene_frame).
KernelGlobals kernel_globals(const PreparedScene &scene, const FrameParams &frame);

// Cycles' adaptive sampling (kernel/film/adaptive_sampling.h and
// integrator/adaptive_sampling.cpp): after sample index s > min_samples with
// s % step == step - 1, a pixel whose error |I - A|_1 / (1e-4 + sqrt(sum I))
// (sum I instead of its root once above 1), over the mean I of all its
// samples and the mean A of its class-A half (sample_is_class_a, integrator.h:
// twice their sum over all), falls
// below 5 * threshold stops; a stopped pixel beside a sampling one in x, then
// in y, samples on (Cycles' filter), so no block stops alone.
struct AdaptiveSettings {
  float threshold = 0.0f;  // Cycles' Noise Threshold; 0: adaptive sampling off
  uint32_t min_samples = 0;
  uint32_t step = 16;  // a power of two, as Cycles'
};

struct RenderSettings {
  FrameParams frame{};  // camera, film, window, mode, bounces, seed
  uint32_t samples = 16;
  int threads = 0;
  double update_interval = 0.25;
  bool want_passes = false;
  double time_limit = 0.0;  // seconds; the render ends with the pass that reaches it; 0: none
  AdaptiveSettings adaptive;
};

// Per-pixel accumulation over the full frame (row 0 at the top).
struct Accumulation {
  uint32_t width = 0, height = 0;
  std::vector<float> sum;         // 4 per pixel: rgb, alpha
  std::vector<float> sum_sq;      // 3 per pixel
  std::vector<float> shift;       // 3 per pixel: the pixel's first radiance K of the render
  std::vector<float> sum_dev;     // 3 per pixel: sum of L - K
  std::vector<float> sum_sq_dev;  // 3 per pixel: sum of (L - K)^2
  std::vector<float> albedo;      // 3 per pixel (sums)
  std::vector<float> normal;      // 3 per pixel (sums)
  std::vector<float> depth;       // 1 per pixel (nearest)
  std::vector<uint32_t> count;
  std::vector<float> sum_class_a;  // 3 per pixel: class-A samples' radiance (adaptive only)
  std::vector<uint8_t> converged;  // 1 per pixel: stopped by adaptive sampling
};

// The end of a pass that starts at sample `begin` and would end at `end`,
// brought forward to the next sample after which adaptive sampling checks.
uint32_t adaptive_pass_end(const AdaptiveSettings &a, uint32_t begin, uint32_t end);

// Whether adaptive sampling checks once `done` samples are taken.
bool adaptive_checks_after(const AdaptiveSettings &a, uint32_t done);

// Marks the window's converged pixels in acc.converged (sum, sum_class_a, count
// read); returns whether every pixel of the window has converged.
bool adaptive_update(const AdaptiveSettings &a, const FrameParams &frame, Accumulation &acc);

struct RenderStats {
  uint64_t rays = 0;
  double seconds = 0.0;
  uint32_t samples_done = 0;  // completed by every pixel of the window still sampling
  bool cancelled = false;
  bool time_limited = false;  // stopped by RenderSettings::time_limit
  bool converged = false;     // adaptive sampling stopped every pixel
};

// Renders progressively in passes of whole samples. `poll(stats, pass_end)`
// runs on the calling thread about every 20 ms and after each pass (then with
// pass_end = true, the workers joined, so `acc` may be read); it returns true
// to cancel. An exception from poll stops the render and propagates after the
// workers have joined.
RenderStats render_progressive(const PreparedScene &scene, const RenderSettings &settings,
                               Accumulation &acc,
                               const std::function<bool(const RenderStats &, bool)> &poll);

}  // namespace fastlerp
