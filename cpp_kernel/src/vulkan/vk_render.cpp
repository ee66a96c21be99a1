// The path tracer on a Vulkan device (vk_render.h).
#include "vk_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

#include "vk_runtime.h"

namespace fastlerp::vk {
namespace {

const uint32_t kRenderSpirv[] =
#include "render.spv.inc"
    ;
const uint32_t kLightParitySpirv[] =
#include "light_parity.spv.inc"
    ;

static_assert(
    FL_BINDING_NODES == 0 && FL_BINDING_TRI_VERTS == 1 && FL_BINDING_TRI_NORMALS == 2 &&
        FL_BINDING_TRI_MATERIAL == 3 && FL_BINDING_MATERIALS == 4 && FL_BINDING_LIGHTS == 5 &&
        FL_BINDING_LIGHT_CDF == 6 && FL_BINDING_FRAME == 7 && FL_BINDING_ACCUM == 8 &&
        FL_BINDING_COUNTERS == 9 && FL_BINDING_LIGHT_TREE == 10 && FL_BINDING_TRI_LIGHT == 11 &&
        FL_BINDING_TRI_UVS == 12 && FL_BINDING_TEXTURE_REFS == 13 &&
        FL_BINDING_TEXTURE_IMAGES == 14 && FL_BINDING_TEXELS == 15 && FL_BINDING_CONVERGED == 16 &&
        FL_BINDING_MEASURED == 17 && FL_RENDER_BINDING_COUNT == 18,
    "the scene's first seven buffers are bound in upload order, then frame, accum, "
    "counters, then the scene's light tree, triangle lights and textures, then the converged "
    "pixels, then the measured BRDFs (the scene's last buffer)");
constexpr size_t kSceneBuffersBeforeFrame = 7;
static_assert(FL_LIGHT_PARITY_BINDING_QUERIES == FL_RENDER_BINDING_COUNT &&
                  FL_LIGHT_PARITY_BINDING_RECORDS == FL_RENDER_BINDING_COUNT + 1 &&
                  FL_LIGHT_PARITY_BINDING_COUNT == FL_RENDER_BINDING_COUNT + 2,
              "the light parity shader binds the path tracer's set, then queries and records");

constexpr double kDispatchSeconds = 0.025;  // what a dispatch should take
constexpr double kPollSeconds = 0.02;
// The limit of a pipeline's first dispatch, when a driver may compile the shader
// (lavapipe's JIT of the path tracer took 27-34 s on a loaded 2-core VM) and
// timeout_s would otherwise report a slow compile as a hung dispatch.
constexpr double kColdDispatchSeconds = 600.0;
// Paths of the first dispatch on a hardware device, before its speed is known.
constexpr uint64_t kFirstPaths = 1 << 18;
// Paths in flight a device is given: a small window gets more accumulation
// slots per pixel so that its samples run side by side. A software device
// (llvmpipe) draws one sample per invocation and dispatch, for its loop
// limit (render.comp), so its slots alone make a dispatch's paths.
constexpr uint64_t kPathsInFlightHardware = 1 << 20;
constexpr uint64_t kPathsInFlightSoftware = 1 << 12;
constexpr uint32_t kMaxSlots = 64;
constexpr uint32_t kProbeIterations = 2;

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <typename T>
VkDeviceSize bytes_of(const std::vector<T> &v) {
  return VkDeviceSize(v.size()) * sizeof(T);
}

// The scene's buffers on `dev`, uploaded on first use and kept (dev.resident).
std::shared_ptr<BufferSet> resident_scene(Device &dev, uint64_t key, const PreparedScene &s,
                                          double timeout_s) {
  auto found = dev.resident.find(key);
  if (found != dev.resident.end()) return found->second;
  struct Part {
    const void *data;
    VkDeviceSize bytes;
    std::string what;
  };
  const std::string tris = std::to_string(s.tri_material.size()) + " triangles";
  const Part parts[] = {
      {s.nodes.data(), bytes_of(s.nodes), "BVH (" + std::to_string(s.nodes.size()) + " nodes)"},
      {s.tri_verts.data(), bytes_of(s.tri_verts), "triangle corners (" + tris + ")"},
      {s.tri_normals.data(), bytes_of(s.tri_normals), "triangle normals (" + tris + ")"},
      {s.tri_material.data(), bytes_of(s.tri_material), "triangle materials (" + tris + ")"},
      {s.materials.data(), bytes_of(s.materials), "materials"},
      {s.lights.data(), bytes_of(s.lights), "lights (" + std::to_string(s.lights.size()) + ")"},
      {s.light_cdf.data(), bytes_of(s.light_cdf), "light CDF"},
      {s.light_tree.data(), bytes_of(s.light_tree), "light tree"},
      {s.tri_light.data(), bytes_of(s.tri_light), "triangle lights (" + tris + ")"},
      {s.tri_uvs.data(), bytes_of(s.tri_uvs), "triangle UVs (" + tris + ")"},
      {s.texture_refs.data(), bytes_of(s.texture_refs), "texture inputs"},
      {s.texture_images.data(), bytes_of(s.texture_images), "texture images"},
      {s.texels.data(), bytes_of(s.texels),
       "textures (" + std::to_string(bytes_of(s.texels) >> 20) + " MiB)"},
      {s.measured.data(), bytes_of(s.measured),
       "measured BRDFs (" + std::to_string(bytes_of(s.measured) >> 20) + " MiB)"},
  };
  VkDeviceSize total = 0;
  try {
    for (const Part &p : parts) {
      check_buffer_size(dev, p.bytes, true, ("the scene's " + p.what).c_str());
      total += p.bytes;
    }
    check_device_local_size(dev, total, "the scene");
  } catch (const Error &e) {
    if (e.kind != ErrorKind::Limit) throw;
    throw Error(ErrorKind::Limit, std::string(e.what()) +
                                      ": the scene is too large for this Vulkan device; render "
                                      "it with backend='cpu'");
  }

  auto set = std::make_shared<BufferSet>(dev);
  std::vector<size_t> staged;
  VkDeviceSize staged_bytes = 0;
  for (size_t i = 0; i < std::size(parts); ++i) {
    set->buffers.push_back(create_buffer(
        dev, parts[i].bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
        true, parts[i].what.c_str()));
    if (set->buffers.back().mapped) {
      std::memcpy(set->buffers.back().mapped, parts[i].data, parts[i].bytes);
    } else {
      staged.push_back(i);
      staged_bytes += parts[i].bytes;
    }
  }
  if (!staged.empty()) {
    auto job = std::make_unique<Job>(dev);
    job->uses.push_back(set);
    job->buffers.push_back(create_buffer(dev, staged_bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false,
                                         "the scene's staging buffer"));
    auto *staging = static_cast<uint8_t *>(job->buffers[0].mapped);
    job_record(*job, nullptr);
    VkDeviceSize offset = 0;
    for (size_t i : staged) {
      std::memcpy(staging + offset, parts[i].data, parts[i].bytes);
      job_copy(*job, job->buffers[0].buffer, set->buffers[i].buffer, offset, 0, parts[i].bytes);
      offset += parts[i].bytes;
    }
    job_submit_and_wait(job, timeout_s);
  }
  dev.resident[key] = set;
  return set;
}

// The path tracer's bindings 0 .. FL_RENDER_BINDING_COUNT - 1: the scene's
// buffers (resident_scene's order) with the frame, accumulators, counters and
// converged pixels between them.
std::vector<VkBuffer> render_bindings(const BufferSet &scene, VkBuffer frame, VkBuffer accum,
                                      VkBuffer counters, VkBuffer converged) {
  std::vector<VkBuffer> bindings;
  const std::vector<Buffer> &parts = scene.buffers;
  for (size_t i = 0; i < kSceneBuffersBeforeFrame; ++i) bindings.push_back(parts[i].buffer);
  bindings.push_back(frame);
  bindings.push_back(accum);
  bindings.push_back(counters);
  for (size_t i = kSceneBuffersBeforeFrame; i + 1 < parts.size(); ++i)
    bindings.push_back(parts[i].buffer);
  bindings.push_back(converged);
  bindings.push_back(parts.back().buffer);
  return bindings;
}

// Buffers of a render job, in job.buffers.
enum RenderBuffer { kAccum, kCounters, kFrame, kUpload, kReadback, kConverged, kConvergedUpload };

// The render job `id` of `dev`; a device recreated since the render began
// (a loss seen by another call) has lost it.
Job &render_job(Device &dev, uint64_t generation, uint64_t id) {
  auto it = dev.jobs.find(id);
  if (dev.generation != generation || it == dev.jobs.end())
    throw Error(ErrorKind::DeviceLost,
                "the Vulkan device " + dev.info.name +
                    " was lost during the render (VK_ERROR_DEVICE_LOST); it is recreated on "
                    "next use");
  return *it->second;
}

// Adds slot a's sums of deviations from its shift to the pixel's (shift k,
// sum_dev d, sum_sq_dev q), taking a's shift for the pixel's when `first`:
// with delta = K_a - k, the sums of L - k over a's samples are d_a + n delta
// and q_a + 2 delta d_a + n delta^2 (in double, rounded once).
void add_deviations(const PixelAccum &a, bool first, float *k, float *d, float *q) {
  const float ka[3] = {a.shift.x, a.shift.y, a.shift.z};
  const float da[3] = {a.sum_dev.x, a.sum_dev.y, a.sum_dev.z};
  const float qa[3] = {a.sum_sq_dev.x, a.sum_sq_dev.y, a.sum_sq_dev.z};
  for (int c = 0; c < 3; ++c) {
    if (first) k[c] = ka[c];
    const double delta = double(ka[c]) - double(k[c]), n = double(a.count);
    d[c] = float(double(d[c]) + double(da[c]) + n * delta);
    q[c] = float(double(q[c]) + double(qa[c]) + 2.0 * delta * double(da[c]) + n * delta * delta);
  }
}

// Sums the slots of the read-back accumulators into the frame's pixels; with
// `adaptive`, their class-A sums into acc.sum_class_a too.
void read_accumulation(const PixelAccum *slots_data, uint32_t slots, const FrameParams &f,
                       bool want_passes, bool adaptive, Accumulation &acc) {
  const size_t pixels = size_t(f.width) * f.height;
  acc.width = f.width;
  acc.height = f.height;
  acc.sum.assign(4 * pixels, 0.0f);
  acc.sum_sq.assign(3 * pixels, 0.0f);
  acc.shift.assign(3 * pixels, 0.0f);
  acc.sum_dev.assign(3 * pixels, 0.0f);
  acc.sum_sq_dev.assign(3 * pixels, 0.0f);
  acc.count.assign(pixels, 0);
  if (want_passes) {
    acc.albedo.assign(3 * pixels, 0.0f);
    acc.normal.assign(3 * pixels, 0.0f);
    acc.depth.assign(pixels, INFINITY);
  }
  if (adaptive) acc.sum_class_a.assign(3 * pixels, 0.0f);
  const uint32_t ww = f.x1 - f.x0, wh = f.y1 - f.y0;
  for (uint32_t slot = 0; slot < slots; ++slot) {
    for (uint32_t y = 0; y < wh; ++y) {
      for (uint32_t x = 0; x < ww; ++x) {
        const PixelAccum &a = slots_data[(size_t(slot) * wh + y) * ww + x];
        const size_t i = size_t(f.y0 + y) * f.width + (f.x0 + x);
        float *sum = &acc.sum[4 * i];
        sum[0] += a.sum.x, sum[1] += a.sum.y, sum[2] += a.sum.z, sum[3] += a.sum.w;
        float *sq = &acc.sum_sq[3 * i];
        sq[0] += a.sum_sq.x, sq[1] += a.sum_sq.y, sq[2] += a.sum_sq.z;
        if (a.count > 0)
          add_deviations(a, acc.count[i] == 0, &acc.shift[3 * i], &acc.sum_dev[3 * i],
                         &acc.sum_sq_dev[3 * i]);
        acc.count[i] += a.count;
        if (adaptive) {
          float *half = &acc.sum_class_a[3 * i];
          half[0] += a.sum_class_a.x, half[1] += a.sum_class_a.y, half[2] += a.sum_class_a.z;
        }
        if (want_passes && a.count > 0) {
          float *al = &acc.albedo[3 * i];
          al[0] += a.albedo.x, al[1] += a.albedo.y, al[2] += a.albedo.z;
          float *nn = &acc.normal[3 * i];
          nn[0] += a.normal.x, nn[1] += a.normal.y, nn[2] += a.normal.z;
          acc.depth[i] = std::min(acc.depth[i], a.depth);
        }
      }
    }
  }
}

// Frees the render's job however the render ends.
struct JobRelease {
  uint32_t device;
  uint64_t generation = 0;
  uint64_t id;
  ~JobRelease() {
    if (generation) release_job(device, generation, id);
  }
};

}  // namespace

RenderStats render_on_device(uint32_t device, const PreparedScene &scene, uint64_t scene_key,
                             const RenderSettings &settings, double timeout_s, bool want_images,
                             Accumulation &acc,
                             const std::function<bool(const RenderStats &, bool)> &poll) {
  const FrameParams frame = scene_frame(scene, settings.frame);
  const uint32_t ww = frame.x1 - frame.x0, wh = frame.y1 - frame.y0;
  const uint32_t tiles_x = (ww + FL_RENDER_TILE - 1) / FL_RENDER_TILE;
  const uint32_t tiles_y = (wh + FL_RENDER_TILE - 1) / FL_RENDER_TILE;
  const uint64_t row_paths = uint64_t(tiles_x) * FL_RENDER_WORKGROUP_SIZE;  // one tile row
  const uint64_t window = uint64_t(ww) * wh;
  const uint32_t samples = settings.samples;
  const bool adaptive = settings.adaptive.threshold > 0.0f;
  const VkDeviceSize mask_bytes = VkDeviceSize(window) * sizeof(uint32_t);
  if (adaptive) acc.converged.assign(size_t(frame.width) * frame.height, 0);

  RenderStats stats;
  const double t_start = now_seconds();
  JobRelease release{device, 0, unique_id()};
  uint32_t slots = 1;
  VkDeviceSize accum_bytes = 0;
  bool software = false;
  uint64_t want_paths = kFirstPaths;  // of the next dispatch
  uint64_t max_paths = UINT64_MAX;

  // Set-up: the scene (uploaded once per device), the render's buffers, the
  // frame copied in and the accumulators zeroed by the first submission.
  with_device(device, [&](Device &dev) {
    software = dev.info.type == VK_PHYSICAL_DEVICE_TYPE_CPU;
    uint64_t in_flight = software ? kPathsInFlightSoftware : kPathsInFlightHardware;
    if (dev.hardware_plan.in_flight) {
      software = false;
      in_flight = dev.hardware_plan.in_flight;
      want_paths = dev.hardware_plan.first_paths;
      max_paths = dev.hardware_plan.max_paths;
    }
    const uint64_t want = std::max<uint64_t>(1, in_flight / std::max<uint64_t>(window, 1));
    while (slots * 2 <= std::min<uint64_t>({want, kMaxSlots, samples})) slots *= 2;
    const VkDeviceSize range = max_storage_range(dev);
    while (slots > 1 && window * slots * sizeof(PixelAccum) > range) slots /= 2;
    accum_bytes = VkDeviceSize(window) * slots * sizeof(PixelAccum);
    const std::string image =
        "the image's accumulators (" + std::to_string(ww) + "x" + std::to_string(wh) + " pixels)";
    check_buffer_size(dev, accum_bytes, true, image.c_str());
    if (tiles_x > dev.info.max_compute_workgroup_count_x ||
        tiles_y > dev.info.max_compute_workgroup_count_y)
      throw Error(ErrorKind::Limit, "the image of " + std::to_string(ww) + "x" +
                                        std::to_string(wh) +
                                        " pixels needs more workgroups "
                                        "than the device's maxComputeWorkGroupCount");

    std::shared_ptr<BufferSet> scene_buffers = resident_scene(dev, scene_key, scene, timeout_s);
    const Pipeline &pipeline = device_pipeline(dev, kRenderSpirv, sizeof kRenderSpirv,
                                               FL_RENDER_BINDING_COUNT, sizeof(RenderPush));
    check_device_local_size(dev, accum_bytes, image.c_str());
    auto job = std::make_unique<Job>(dev);
    job->uses.push_back(scene_buffers);
    const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT |
                                       VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                                       VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    job->buffers.push_back(create_buffer(dev, accum_bytes, storage, true, image.c_str()));
    job->buffers.push_back(
        create_buffer(dev, sizeof(RenderCounters), storage, true, "the render's counters"));
    job->buffers.push_back(create_buffer(dev, sizeof(FrameParams), storage, true, "the frame"));
    job->buffers.push_back(create_buffer(dev, sizeof(FrameParams), VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                         false, "the frame's staging buffer"));
    job->buffers.push_back(create_buffer(dev, accum_bytes + sizeof(RenderCounters),
                                         VK_BUFFER_USAGE_TRANSFER_DST_BIT, false,
                                         "the read-back buffer"));
    job->buffers.push_back(create_buffer(dev, mask_bytes, storage, true, "the converged pixels"));
    job->buffers.push_back(create_buffer(dev, mask_bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false,
                                         "the converged pixels' staging buffer"));
    job_bind(
        *job, pipeline,
        render_bindings(*scene_buffers, job->buffers[kFrame].buffer, job->buffers[kAccum].buffer,
                        job->buffers[kCounters].buffer, job->buffers[kConverged].buffer));
    std::memcpy(job->buffers[kUpload].mapped, &frame, sizeof frame);
    job_record(*job, nullptr);
    job_copy(*job, job->buffers[kUpload].buffer, job->buffers[kFrame].buffer, 0, 0, sizeof frame);
    job_fill_zero(*job, job->buffers[kAccum].buffer);
    job_fill_zero(*job, job->buffers[kCounters].buffer);
    job_fill_zero(*job, job->buffers[kConverged].buffer);
    job_submit_and_wait(job, timeout_s);
    release.generation = dev.generation;
    dev.jobs[release.id] = std::move(job);
  });

  std::exception_ptr error;
  bool cancel = false;
  double last_poll = now_seconds();
  auto call_poll = [&](bool image_ready) {
    stats.seconds = now_seconds() - t_start;
    last_poll = now_seconds();
    try {
      if (poll(stats, image_ready)) cancel = true;
    } catch (...) {
      error = std::current_exception();
      cancel = true;
    }
  };

  // Waits for the job's submission, polling every kPollSeconds; returns its seconds.
  auto wait = [&](double limit_s) -> double {
    const double t0 = now_seconds();
    for (;;) {
      bool done = with_device(device, [&](Device &dev) {
        Job &job = render_job(dev, release.generation, release.id);
        double left = limit_s - (now_seconds() - t0);
        if (job_wait(job, std::max(0.0, std::min(kPollSeconds, left)))) return true;
        if (now_seconds() - t0 >= limit_s) {
          auto it = dev.jobs.find(release.id);
          std::unique_ptr<Job> timed_out = std::move(it->second);
          dev.jobs.erase(it);
          job_timed_out(timed_out, limit_s);
        }
        return false;
      });
      if (done) return now_seconds() - t0;
      if (!cancel) call_poll(false);
    }
  };

  // Copies the accumulators and counters to the host and sums them into acc;
  // throws Error(Limit) if the driver cut paths short.
  auto read_back = [&]() {
    with_device(device, [&](Device &dev) {
      Job &job = render_job(dev, release.generation, release.id);
      job_record(job, nullptr);
      job_copy(job, job.buffers[kAccum].buffer, job.buffers[kReadback].buffer, 0, 0, accum_bytes);
      job_copy(job, job.buffers[kCounters].buffer, job.buffers[kReadback].buffer, 0, accum_bytes,
               sizeof(RenderCounters));
      job_submit(job);
    });
    wait(timeout_s);
    with_device(device, [&](Device &dev) {
      Job &job = render_job(dev, release.generation, release.id);
      const auto *base = static_cast<const uint8_t *>(job.buffers[kReadback].mapped);
      read_accumulation(reinterpret_cast<const PixelAccum *>(base), slots, frame,
                        settings.want_passes, adaptive, acc);
      RenderCounters c;
      std::memcpy(&c, base + accum_bytes, sizeof c);
      stats.rays = uint64_t(c.rays_lo) | (uint64_t(c.rays_hi) << 32);
      if (c.cut_short)
        throw Error(ErrorKind::Limit,
                    std::to_string(c.cut_short) + " shader invocations on " + dev.info.name +
                        " had their loops cut short by the driver (llvmpipe ends them after "
                        "65535 iterations), so the image would be wrong: render a simpler scene "
                        "(fewer lights or bounces), or with backend='cpu'");
    });
  };

  // Sends acc.converged of the window to the device.
  auto upload_converged = [&]() {
    with_device(device, [&](Device &dev) {
      Job &job = render_job(dev, release.generation, release.id);
      auto *mask = static_cast<uint32_t *>(job.buffers[kConvergedUpload].mapped);
      for (uint32_t y = 0; y < wh; ++y)
        for (uint32_t x = 0; x < ww; ++x)
          mask[size_t(y) * ww + x] =
              acc.converged[size_t(frame.y0 + y) * frame.width + frame.x0 + x];
      job_record(job, nullptr);
      job_copy(job, job.buffers[kConvergedUpload].buffer, job.buffers[kConverged].buffer, 0, 0,
               mask_bytes);
      job_submit(job);
    });
    wait(timeout_s);
  };

  double last_image = -1e30;
  uint32_t pass_begin = 0;
  while (pass_begin < samples && !cancel) {
    // A pass: samples [pass_begin, pass_end) of every pixel, in dispatches of tile rows.
    uint64_t n = software ? slots : want_paths / (uint64_t(tiles_y) * row_paths) / slots * slots;
    n = std::min<uint64_t>(std::max<uint64_t>(n, slots), samples - pass_begin);
    const uint32_t pass_end =
        adaptive_pass_end(settings.adaptive, pass_begin, pass_begin + uint32_t(n));
    n = pass_end - pass_begin;
    uint32_t row = 0;
    while (row < tiles_y && !cancel) {
      uint32_t rows = uint32_t(
          std::min<uint64_t>(tiles_y - row, std::max<uint64_t>(1, want_paths / (n * row_paths))));
      bool cold = false;
      with_device(device, [&](Device &dev) {
        Job &job = render_job(dev, release.generation, release.id);
        const Pipeline &pipeline = device_pipeline(dev, kRenderSpirv, sizeof kRenderSpirv,
                                                   FL_RENDER_BINDING_COUNT, sizeof(RenderPush));
        cold = !pipeline.dispatched;
        pipeline.dispatched = true;
        job_record(job, &pipeline);
        RenderPush push{pass_begin, pass_end, slots, row, kProbeIterations, 0, 0, 0};
        job_dispatch(job, pipeline, &push, tiles_x, rows, slots);
        job_submit(job);
      });
      const double seconds = wait(cold ? std::max(timeout_s, kColdDispatchSeconds) : timeout_s);
      const double paths = double(n) * rows * row_paths;
      const double fitting = kDispatchSeconds * paths / std::max(seconds, 1e-6);
      want_paths = uint64_t(std::max(1.0, std::min({fitting, 4.0 * paths, double(max_paths)})));
      row += rows;
      if (!cancel && now_seconds() - last_poll >= kPollSeconds && row < tiles_y) call_poll(false);
    }
    if (row < tiles_y) break;  // cancelled inside the pass
    pass_begin = pass_end;
    stats.samples_done = pass_end;
    if (cancel) break;
    const double t = now_seconds() - t_start;
    const bool check = adaptive_checks_after(settings.adaptive, pass_end);
    bool image = want_images && t - last_image >= settings.update_interval && pass_end < samples;
    if (image || check) read_back();
    if (image) last_image = t;
    if (check) {
      stats.converged = adaptive_update(settings.adaptive, frame, acc);
      if (!stats.converged) upload_converged();
    }
    stats.time_limited = settings.time_limit > 0.0 && t >= settings.time_limit;
    call_poll(image);
    if (stats.converged || stats.time_limited) break;
  }
  read_back();
  stats.cancelled = cancel && !error;
  stats.seconds = now_seconds() - t_start;
  if (error) std::rethrow_exception(error);
  return stats;
}

std::vector<LightRecord> light_records_on_device(uint32_t device, const PreparedScene &scene,
                                                 uint64_t scene_key, const FrameParams &frame,
                                                 uint32_t op,
                                                 const std::vector<LightQuery> &queries,
                                                 double timeout_s) {
  const uint32_t count = uint32_t(queries.size());
  std::vector<LightRecord> out(count);
  if (count == 0) return out;
  return with_device(device, [&](Device &dev) {
    const VkDeviceSize query_bytes = VkDeviceSize(count) * sizeof(LightQuery);
    const VkDeviceSize record_bytes = VkDeviceSize(count) * sizeof(LightRecord);
    std::shared_ptr<BufferSet> scene_buffers = resident_scene(dev, scene_key, scene, timeout_s);
    const Pipeline &pipeline =
        device_pipeline(dev, kLightParitySpirv, sizeof kLightParitySpirv,
                        FL_LIGHT_PARITY_BINDING_COUNT, sizeof(LightParityPush));
    auto job = std::make_unique<Job>(dev);
    job->uses.push_back(scene_buffers);
    std::memcpy(job_add_buffer(*job, sizeof(FrameParams), "the frame"), &frame, sizeof frame);
    std::memcpy(job_add_buffer(*job, query_bytes, "the light queries"), queries.data(),
                size_t(query_bytes));
    job_add_buffer(*job, record_bytes, "the light records");
    // The path tracer's accumulators, counters and converged pixels are not
    // read by light_parity.comp: the queries stand in for them.
    const VkBuffer query_buffer = job->buffers[1].buffer;
    std::vector<VkBuffer> bindings = render_bindings(*scene_buffers, job->buffers[0].buffer,
                                                     query_buffer, query_buffer, query_buffer);
    bindings.push_back(query_buffer);
    bindings.push_back(job->buffers[2].buffer);
    job_bind(*job, pipeline, bindings);
    job_record(*job, &pipeline);
    const uint32_t per_dispatch =
        std::min<uint32_t>(dev.info.max_compute_workgroup_count_x, 4096) * FL_PARITY_WORKGROUP_SIZE;
    for (uint32_t first = 0; first < count;) {
      const uint32_t n = std::min(count - first, per_dispatch);
      LightParityPush push{op, first, first + n, 0};
      job_dispatch(*job, pipeline, &push,
                   (n + FL_PARITY_WORKGROUP_SIZE - 1) / FL_PARITY_WORKGROUP_SIZE);
      first += n;
    }
    const bool cold = !pipeline.dispatched;
    pipeline.dispatched = true;
    job_submit_and_wait(job, cold ? std::max(timeout_s, kColdDispatchSeconds) : timeout_s);
    std::memcpy(out.data(), job->buffers[2].mapped, size_t(record_bytes));
    return out;
  });
}

}  // namespace fastlerp::vk
