// The path tracer on a Vulkan device: render.comp over the scene buffers of
// layout.h, with the contract of render_progressive (render.h).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "../render.h"

namespace fastlerp::vk {

// Renders on Vulkan device `device` as render_progressive does, in passes of
// whole samples made of dispatches sized to take about 25 ms. poll(stats,
// image_ready) runs on the calling thread about every 20 ms and after each
// pass; image_ready says that `acc` has just been read back from the device,
// which happens after a pass at most every update_interval seconds when
// want_images, and always before returning. `scene_key` names the scene's
// upload, kept on the device until release_resident(scene_key). A dispatch
// still running after timeout_s throws Error(Timeout), a device loss
// Error(DeviceLost), a buffer beyond a device limit Error(Limit).
RenderStats render_on_device(uint32_t device, const PreparedScene &scene, uint64_t scene_key,
                             const RenderSettings &settings, double timeout_s, bool want_images,
                             Accumulation &acc,
                             const std::function<bool(const RenderStats &, bool)> &poll);

// light_api.h's light_record(op, q) for each query, computed by
// light_parity.comp on `device` over the scene's upload (`scene_key`, as
// render_on_device's) with `frame` (from scene_frame); the queries of an op on
// one light must name lights of the scene. Errors as render_on_device's.
std::vector<LightRecord> light_records_on_device(uint32_t device, const PreparedScene &scene,
                                                 uint64_t scene_key, const FrameParams &frame,
                                                 uint32_t op,
                                                 const std::vector<LightQuery> &queries,
                                                 double timeout_s);

}  // namespace fastlerp::vk
