#include "render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "bvh_build.h"
#include "fastlerp/integrator.h"
#include "fastlerp/materials.h"
#include "fastlerp/textures.h"
#include "light_tree.h"

namespace fastlerp {
namespace {

constexpr uint32_t kTile = 16;
constexpr uint64_t kPathsPerPass = 1 << 16;
// Light selection weights are capped so that their sum (at most 2^25 lights)
// stays a finite float.
constexpr float kMaxLightWeight = 1e30f;
// A film channel's sum of squares stays finite over the most samples a pixel takes.
static_assert(double(FL_MAX_SAMPLE_RADIANCE) * FL_MAX_SAMPLE_RADIANCE * FL_SAMPLER_MAX_SAMPLES <
                  double(FL_FLT_MAX),
              "FL_MAX_SAMPLE_RADIANCE is too large for FL_SAMPLER_MAX_SAMPLES samples");

// Runs `worker` on up to `wanted` threads and waits, calling `idle()` about
// every 20 ms meanwhile. A thread that cannot be created is not an error: the
// threads that started do the work, or the calling thread when none did.
void run_workers(int wanted, const std::function<void()> &worker,
                 const std::function<void()> &idle) {
  std::mutex mu;
  std::condition_variable cv;
  int running = 0;
  std::vector<std::thread> pool;
  pool.reserve(size_t(wanted));
  for (int t = 0; t < wanted; ++t) {
    {
      std::lock_guard<std::mutex> lock(mu);
      ++running;
    }
    try {
      pool.emplace_back([&] {
        worker();
        std::lock_guard<std::mutex> lock(mu);
        if (--running == 0) cv.notify_all();
      });
    } catch (const std::system_error &) {  // the system's thread limit: use what started
      std::lock_guard<std::mutex> lock(mu);
      --running;
      break;
    }
  }
  if (pool.empty()) {
    worker();
    return;
  }
  {
    std::unique_lock<std::mutex> lock(mu);
    while (running > 0) {
      if (cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return running == 0; })) break;
      lock.unlock();
      idle();
      lock.lock();
    }
  }
  for (auto &th : pool) th.join();
}

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool finite3(const float *p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

// The lights of the scene in lights.h' order (infinite, other analytic,
// emissive triangles), their power CDF and light tree, and tri_light.
// Whether a bounded light's power and tree bounds are finite: a light at the
// edge of float32 (an emissive triangle of huge corners) would poison the
// light tree's build; it is not light-sampled (BSDF rays still see it).
bool finite_bounds(const Light &l, const TriVerts &tv) {
  float p = light_power(l, tv);
  LightTreeNode b = light_bounds(l, tv);
  return std::isfinite(p) && finite3(&b.lo.x) && finite3(&b.hi.x) && std::isfinite(b.phi);
}

void pack_lights(const std::vector<Light> &given, PreparedScene &s) {
  const TriVerts none{};
  for (size_t i = 0; i < given.size(); ++i) {
    const Light &l = given[i];
    const float fields[] = {l.area, l.radius, l.cos_half_spot, l.spot_smooth, l.cos_radius};
    bool finite =
        finite3(&l.p.x) && finite3(&l.u.x) && finite3(&l.v.x) && finite3(&l.axis.x) &&
        finite3(&l.radiance.x) &&
        std::all_of(std::begin(fields), std::end(fields), [](float f) { return std::isfinite(f); });
    if (!finite)
      throw std::invalid_argument("light " + std::to_string(i) +
                                  " has a non-finite position, axis, size or radiance in float32");
  }
  for (int pass = 0; pass < 2; ++pass) {  // the infinite lights first
    for (const Light &l : given) {
      if (l.type > FL_LIGHT_ENV)
        throw std::invalid_argument("light of unknown type " + std::to_string(l.type));
      if (l.type == FL_LIGHT_ENV) {
        uint64_t w = uint64_t(l.u.x), h = uint64_t(l.u.y);
        if (l.index >= s.texture_images.size() || w == 0 || h == 0 ||
            FL_GGX_TABLES_WORDS + (h + 1) + h * (w + 1) + w * h > s.texels.size())
          throw std::invalid_argument("the environment light's image or table is out of range");
      }
      if (light_is_infinite(l) != (pass == 0)) continue;
      bool lit = light_is_infinite(l) ? fl_luminance(l.radiance) > 0.0f
                                      : light_power(l, none) > 0.0f && finite_bounds(l, none);
      if (!lit || !std::isfinite(fl_luminance(l.radiance))) continue;
      s.lights.push_back(l);
    }
    if (pass == 0) s.infinite_light_count = uint32_t(s.lights.size());
  }
  s.analytic_light_count = uint32_t(s.lights.size());
  s.tri_light.assign(s.tri_material.size(), FL_NO_LIGHT);
  for (size_t j = 0; j < s.tri_material.size() && !s.tri_verts.empty(); ++j) {
    const Material &m = s.materials[s.tri_material[j] & FL_TRI_MATERIAL_MASK];
    Light l{};
    l.type = FL_LIGHT_TRIANGLE;
    l.index = uint32_t(j);
    l.radiance = m.emission;
    l.cos_half_spot = -1.0f;
    if (!(light_power(l, s.tri_verts[j]) > 0.0f) || !finite_bounds(l, s.tri_verts[j])) continue;
    s.tri_light[j] = uint32_t(s.lights.size());
    s.lights.push_back(l);
  }
  // Selection weights: power for bounded lights, the bounded total for each
  // sampled infinite light (lights.h).
  std::vector<double> weights(s.lights.size(), 0.0);
  std::vector<LightTreeNode> bounds;
  std::vector<uint32_t> bounded;
  double total_bounded = 0.0;
  for (size_t i = s.infinite_light_count; i < s.lights.size(); ++i) {
    const Light &l = s.lights[i];
    const TriVerts &tv = l.type == FL_LIGHT_TRIANGLE ? s.tri_verts[l.index] : none;
    weights[i] = std::min(light_power(l, tv), kMaxLightWeight);
    total_bounded += weights[i];
    bounds.push_back(light_bounds(l, tv));
    if (l.type != FL_LIGHT_TRIANGLE) bounds.back().flags |= FL_LIGHT_TREE_ANALYTIC;
    bounded.push_back(uint32_t(i));
  }
  for (size_t i = 0; i < s.infinite_light_count; ++i)
    if (light_is_sampled_infinite(s.lights[i]))
      weights[i] = total_bounded > 0.0 ? total_bounded : 1.0;
  double total = 0.0;
  s.light_cdf.reserve(weights.size() + 1);
  for (double w : weights) {
    total += w;
    s.light_cdf.push_back(float(total));
  }
  s.light_total = float(total);
  LightTree tree = light_tree_build(bounds, bounded);
  for (size_t k = 0; k < bounded.size(); ++k) s.lights[bounded[k]].tree_trail = tree.trails[k];
  s.light_tree_nodes = uint32_t(tree.nodes.size());
  s.light_tree = std::move(tree.nodes);
  s.light_tree_depth = tree.depth;
  // keep the buffers non-empty for the GPU
  if (s.lights.empty()) s.lights.push_back(Light{});
  s.light_cdf.push_back(s.light_total);  // guard entry, never picked
  if (s.light_tree.empty()) s.light_tree.push_back(LightTreeNode{});
  if (s.tri_light.empty()) s.tri_light.push_back(FL_NO_LIGHT);
}

}  // namespace

PreparedScene prepare_scene(const SceneInput &in, int threads) {
  double t0 = now_seconds();
  PreparedScene s;
  s.materials = in.materials;
  if (s.materials.empty()) throw std::invalid_argument("the scene has no materials");
  s.texture_refs = in.texture_refs;
  s.texture_images = in.texture_images;
  s.texels = in.texels;
  for (size_t i = 0; i < s.texture_images.size(); ++i) {
    const TextureImage &im = s.texture_images[i];
    uint64_t words = uint64_t(im.width) * im.height * (im.format == FL_TEXEL_RGBA32F ? 4 : 1);
    if (im.width == 0 || im.height == 0 || im.format > FL_TEXEL_RGBA32F ||
        uint64_t(im.offset) + words > s.texels.size())
      throw std::invalid_argument("texture image " + std::to_string(i) +
                                  ": empty, of unknown format or outside the texel buffer");
  }
  for (size_t i = 0; i < s.texture_refs.size(); ++i)
    if (s.texture_refs[i].image >= s.texture_images.size() ||
        s.texture_refs[i].channel > FL_CHANNEL_COLOR)
      throw std::invalid_argument("texture input " + std::to_string(i) +
                                  ": image index or channel out of range");
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const Material &m = s.materials[i];
    for (uint32_t ref : {m.color_tex, m.param_tex, m.normal_tex})
      if (ref != FL_NO_TEXTURE && ref >= s.texture_refs.size())
        throw std::invalid_argument("material " + std::to_string(i) + ": texture input " +
                                    std::to_string(ref) + " out of range");
    if (m.type == FL_MATERIAL_MEASURED &&
        uint64_t(m.table) + FL_MEASURED_FLOATS > in.measured.size())
      throw std::invalid_argument("material " + std::to_string(i) +
                                  ": measured BRDF outside the measured pool");
    if ((m.type == FL_MATERIAL_MIX || m.type == FL_MATERIAL_ADD) &&
        (m.child_a >= s.materials.size() || m.child_b >= s.materials.size()))
      throw std::invalid_argument("material " + std::to_string(i) + ": child out of range");
  }
  // Keep the buffers non-empty for the GPU.
  if (s.texture_refs.empty()) s.texture_refs.push_back(TextureRef{});
  if (s.texture_images.empty()) s.texture_images.push_back(TextureImage{});
  if (s.texels.empty()) s.texels.push_back(0u);
  s.measured = in.measured;
  if (s.measured.empty()) s.measured.push_back(0.0f);
  for (size_t i = 0; i < in.tri_count; ++i) {
    if (in.tri_material[i] >= s.materials.size())
      throw std::invalid_argument("triangle " + std::to_string(i) + ": material index " +
                                  std::to_string(in.tri_material[i]) + " out of range");
  }

  // Keep finite, non-degenerate triangles; the area test is in double, where
  // neither corners near FLT_MAX nor subnormal edges overflow or underflow.
  std::vector<uint32_t> kept;
  std::vector<float> corners;
  kept.reserve(in.tri_count);
  corners.reserve(9 * in.tri_count);
  for (size_t i = 0; i < in.tri_count; ++i) {
    const float *c = in.corners + 9 * i;
    if (!finite3(c) || !finite3(c + 3) || !finite3(c + 6)) {
      s.dropped_non_finite++;
      continue;
    }
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) e1[k] = double(c[3 + k]) - c[k], e2[k] = double(c[6 + k]) - c[k];
    double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                    e1[0] * e2[1] - e1[1] * e2[0]};
    if (!(cr[0] != 0.0 || cr[1] != 0.0 || cr[2] != 0.0)) {
      s.dropped_degenerate++;
      continue;
    }
    kept.push_back(uint32_t(i));
    corners.insert(corners.end(), c, c + 9);
  }

  BvhBuildResult bvh = bvh_build(corners.data(), kept.size(), threads);
  s.nodes = std::move(bvh.nodes);
  s.bvh_depth = bvh.depth;
  size_t n = kept.size();
  s.tri_verts.resize(std::max<size_t>(n, 1));
  s.tri_normals.resize(std::max<size_t>(n, 1));
  s.tri_material.resize(std::max<size_t>(n, 1));
  s.tri_uvs.resize(std::max<size_t>(n, 1));
  for (size_t j = 0; j < n; ++j) {
    uint32_t src = kept[bvh.prim_order[j]];
    const float *c = in.corners + 9 * src;
    s.tri_verts[j] = TriVerts{vec4(c[0], c[1], c[2], 0.0f), vec4(c[3], c[4], c[5], 0.0f),
                              vec4(c[6], c[7], c[8], 0.0f)};
    uint32_t word = in.tri_material[src] & FL_TRI_MATERIAL_MASK;
    if (in.normals && in.smooth && in.smooth[src]) {
      const float *nn = in.normals + 9 * src;
      s.tri_normals[j] =
          TriNormals{vec4(nn[0], nn[1], nn[2], 0.0f), vec4(nn[3], nn[4], nn[5], 0.0f),
                     vec4(nn[6], nn[7], nn[8], 0.0f)};
      if (finite3(nn) && finite3(nn + 3) && finite3(nn + 6)) word |= FL_TRI_SMOOTH_BIT;
    } else {
      s.tri_normals[j] = TriNormals{vec4(0.0f), vec4(0.0f), vec4(0.0f)};
    }
    if (in.uvs && in.has_uvs && in.has_uvs[src]) {
      const float *t = in.uvs + 6 * src;
      s.tri_uvs[j] = TriUVs{vec4(t[0], t[1], t[2], t[3]), vec4(t[4], t[5], 0.0f, 0.0f)};
      bool finite = true;
      for (int k = 0; k < 6; ++k) finite = finite && std::isfinite(t[k]);
      if (finite) word |= FL_TRI_UV_BIT;
    } else {
      s.tri_uvs[j] = TriUVs{vec4(0.0f), vec4(0.0f)};
    }
    s.tri_material[j] = word;
  }

  pack_lights(in.lights, s);
  s.build_seconds = now_seconds() - t0;
  return s;
}

FrameParams scene_frame(const PreparedScene &scene, const FrameParams &in) {
  FrameParams frame = in;
  frame.light_count = scene.light_total > 0.0f ? uint32_t(scene.lights.size()) : 0u;
  frame.light_total = scene.light_total;
  frame.analytic_light_count = scene.analytic_light_count;
  frame.infinite_light_count = scene.infinite_light_count;
  frame.light_tree_nodes = frame.light_count ? scene.light_tree_nodes : 0u;
  frame.sobol_index_mask = sobol_index_mask(frame.total_samples);
  return frame;
}

KernelGlobals kernel_globals(const PreparedScene &s, const FrameParams &frame) {
  return KernelGlobals{
      s.nodes.data(),          s.tri_verts.data(), s.tri_normals.data(), s.tri_material.data(),
      s.materials.data(),      s.lights.data(),    s.light_cdf.data(),   frame,
      s.light_tree.data(),     s.tri_light.data(), s.tri_uvs.data(),     s.texture_refs.data(),
      s.texture_images.data(), s.texels.data(),    s.measured.data()};
}

uint32_t adaptive_pass_end(const AdaptiveSettings &a, uint32_t begin, uint32_t end) {
  if (!(a.threshold > 0.0f)) return end;
  const uint32_t first = (a.min_samples + 1) | (a.step - 1);  // index of the first check
  if (end <= first) return end;
  return std::min(end, std::max(first, begin | (a.step - 1)) + 1);
}

bool adaptive_checks_after(const AdaptiveSettings &a, uint32_t done) {
  if (!(a.threshold > 0.0f) || done == 0) return false;
  const uint32_t s = done - 1;
  return s > a.min_samples && (s & (a.step - 1)) == a.step - 1;
}

bool adaptive_update(const AdaptiveSettings &a, const FrameParams &f, Accumulation &acc) {
  const size_t W = f.width;
  std::vector<uint8_t> &done = acc.converged;
  for (uint32_t y = f.y0; y < f.y1; ++y) {
    for (uint32_t x = f.x0; x < f.x1; ++x) {
      const size_t i = y * W + x;
      if (done[i] || acc.count[i] == 0) continue;
      const float *sum = &acc.sum[4 * i], *half = &acc.sum_class_a[3 * i];
      float diff = 0.0f, intensity = 0.0f;
      for (int c = 0; c < 3; ++c) {
        diff += std::abs(sum[c] - 2.0f * half[c]);
        intensity += sum[c];
      }
      const float inv = 1.0f / float(acc.count[i]);
      diff *= inv, intensity *= inv;
      const float norm = intensity < 1.0f ? std::sqrt(intensity) : intensity;
      done[i] = diff / (1e-4f + norm) < 5.0f * a.threshold;
    }
  }
  // Cycles' box filter: a pixel beside one that samples on samples on too.
  auto filter = [&](uint32_t lines, uint32_t begin, uint32_t end, auto index) {
    for (uint32_t line = 0; line < lines; ++line) {
      bool prev = false;
      for (uint32_t k = begin; k < end; ++k) {
        if (!done[index(line, k)]) {
          if (k > begin && !prev) done[index(line, k - 1)] = 0;
          prev = true;
        } else {
          if (prev) done[index(line, k)] = 0;
          prev = false;
        }
      }
    }
  };
  filter(f.y1 - f.y0, f.x0, f.x1, [&](uint32_t l, uint32_t k) { return (f.y0 + l) * W + k; });
  filter(f.x1 - f.x0, f.y0, f.y1, [&](uint32_t l, uint32_t k) { return k * W + f.x0 + l; });
  for (uint32_t y = f.y0; y < f.y1; ++y)
    for (uint32_t x = f.x0; x < f.x1; ++x)
      if (!done[y * W + x]) return false;
  return true;
}

namespace {

// Adds radiance L to pixel i's sums of deviations from its shift, which the
// pixel's first sample (`first`) sets (PixelAccum in layout.h).
void accumulate_deviation(Accumulation &acc, size_t i, bool first, vec3 L) {
  float *k = &acc.shift[3 * i];
  if (first) k[0] = L.x, k[1] = L.y, k[2] = L.z;
  const float d[3] = {L.x - k[0], L.y - k[1], L.z - k[2]};
  for (int c = 0; c < 3; ++c) {
    acc.sum_dev[3 * i + c] += d[c];
    acc.sum_sq_dev[3 * i + c] += d[c] * d[c];
  }
}

}  // namespace

RenderStats render_progressive(const PreparedScene &scene, const RenderSettings &settings,
                               Accumulation &acc,
                               const std::function<bool(const RenderStats &, bool)> &poll) {
  const FrameParams frame = scene_frame(scene, settings.frame);
  const KernelGlobals kg = kernel_globals(scene, frame);

  const uint32_t W = frame.width, H = frame.height;
  acc.width = W;
  acc.height = H;
  size_t pixels = size_t(W) * H;
  acc.sum.assign(4 * pixels, 0.0f);
  acc.sum_sq.assign(3 * pixels, 0.0f);
  acc.shift.assign(3 * pixels, 0.0f);
  acc.sum_dev.assign(3 * pixels, 0.0f);
  acc.sum_sq_dev.assign(3 * pixels, 0.0f);
  acc.count.assign(pixels, 0);
  if (settings.want_passes) {
    acc.albedo.assign(3 * pixels, 0.0f);
    acc.normal.assign(3 * pixels, 0.0f);
    acc.depth.assign(pixels, INFINITY);
  }
  const bool adaptive = settings.adaptive.threshold > 0.0f;
  if (adaptive) {
    acc.sum_class_a.assign(3 * pixels, 0.0f);
    acc.converged.assign(pixels, 0);
  }

  const uint32_t x0 = frame.x0, y0 = frame.y0, x1 = frame.x1, y1 = frame.y1;
  const uint32_t tiles_x = (x1 - x0 + kTile - 1) / kTile;
  const uint32_t tiles_y = (y1 - y0 + kTile - 1) / kTile;
  const uint32_t tile_count = tiles_x * tiles_y;
  const uint64_t window = uint64_t(x1 - x0) * (y1 - y0);
  const uint32_t per_pass = uint32_t(
      std::max<uint64_t>(1, std::min<uint64_t>(64, kPathsPerPass / std::max<uint64_t>(window, 1))));
  int threads = settings.threads > 0 ? settings.threads
                                     : int(std::max(1u, std::thread::hardware_concurrency()));

  std::atomic<bool> cancel{false};
  std::atomic<uint64_t> rays{0};
  RenderStats stats;
  double t_start = now_seconds();

  auto render_tile = [&](uint32_t tile, uint32_t s_begin, uint32_t s_end) {
    uint32_t tx = x0 + (tile % tiles_x) * kTile, ty = y0 + (tile / tiles_x) * kTile;
    uint64_t local_rays = 0;
    for (uint32_t py = ty; py < std::min(ty + kTile, y1); ++py) {
      for (uint32_t px = tx; px < std::min(tx + kTile, x1); ++px) {
        size_t i = size_t(py) * W + px;
        if (adaptive && acc.converged[i]) continue;
        for (uint32_t s = s_begin; s < s_end; ++s) {
          PathSample ps = path_trace(kg, px, py, frame.first_sample + s);
          local_rays += ps.rays;
          vec3 L = ps.radiance;
          if (!(std::isfinite(L.x) && std::isfinite(L.y) && std::isfinite(L.z))) L = vec3(0.0f);
          L = film_radiance(L);
          float *sum = &acc.sum[4 * i];
          sum[0] += L.x, sum[1] += L.y, sum[2] += L.z, sum[3] += ps.alpha;
          float *sq = &acc.sum_sq[3 * i];
          sq[0] += L.x * L.x, sq[1] += L.y * L.y, sq[2] += L.z * L.z;
          accumulate_deviation(acc, i, s == s_begin && acc.count[i] == 0, L);
          if (adaptive && sample_is_class_a(frame.first_sample + s)) {
            float *half = &acc.sum_class_a[3 * i];
            half[0] += L.x, half[1] += L.y, half[2] += L.z;
          }
          if (settings.want_passes) {
            float *al = &acc.albedo[3 * i];
            al[0] += ps.albedo.x, al[1] += ps.albedo.y, al[2] += ps.albedo.z;
            float *nn = &acc.normal[3 * i];
            nn[0] += ps.normal.x, nn[1] += ps.normal.y, nn[2] += ps.normal.z;
            if (ps.depth < acc.depth[i]) acc.depth[i] = ps.depth;
          }
        }
        acc.count[i] += s_end - s_begin;
      }
    }
    rays.fetch_add(local_rays, std::memory_order_relaxed);
  };

  std::exception_ptr error;
  auto call_poll = [&](bool pass_end) {
    stats.rays = rays.load();
    stats.seconds = now_seconds() - t_start;
    try {
      if (!error && poll(stats, pass_end)) cancel = true;
    } catch (...) {
      error = std::current_exception();
      cancel = true;
    }
  };
  uint32_t s_end = 0;
  for (uint32_t s_begin = 0; s_begin < settings.samples && !cancel.load(); s_begin = s_end) {
    s_end = adaptive_pass_end(settings.adaptive, s_begin,
                              std::min(settings.samples, s_begin + per_pass));
    std::atomic<uint32_t> next_tile{0};
    run_workers(
        threads,
        [&] {
          for (;;) {
            if (cancel.load(std::memory_order_relaxed)) break;
            uint32_t tile = next_tile.fetch_add(1);
            if (tile >= tile_count) break;
            render_tile(tile, s_begin, s_end);
          }
        },
        [&] { call_poll(false); });
    // A fetched tile is rendered whole, so the pass is complete once every tile was
    // fetched, even if a cancel came during it: the image then holds s_end samples.
    if (next_tile.load() >= tile_count) stats.samples_done = s_end;
    if (!cancel.load()) {
      // Workers are joined: the accumulation may be read.
      if (adaptive_checks_after(settings.adaptive, s_end))
        stats.converged = adaptive_update(settings.adaptive, frame, acc);
      stats.time_limited =
          settings.time_limit > 0.0 && now_seconds() - t_start >= settings.time_limit;
      call_poll(true);
      if (stats.converged || stats.time_limited) break;
    }
  }
  stats.cancelled = cancel.load() && !error;
  stats.rays = rays.load();
  stats.seconds = now_seconds() - t_start;
  if (error) std::rethrow_exception(error);
  return stats;
}

}  // namespace fastlerp
