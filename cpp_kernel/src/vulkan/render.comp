// The path tracer on Vulkan: integrator.h's path_trace over the scene
// buffers of layout.h, accumulated per pixel as render.cpp's render_tile
// does. Invocation (x, y) of workgroup (tx, ty, slot) is pixel
// (x0 + 8 tx + x, y0 + 8 (tile_row_begin + ty) + y) and draws, in order, the
// samples s of [sample_begin, sample_end) with s % slots == slot, so that a
// pixel's sums do not depend on how the samples are split into dispatches;
// sample s of the render is the frame's sample first_sample + s. A pixel that
// adaptive sampling has stopped (converged[]) draws none.
#version 460
#extension GL_GOOGLE_include_directive : require

#define FL_RENDER_SHADER
#include "fastlerp/integrator.h"

layout(local_size_x = FL_RENDER_TILE, local_size_y = FL_RENDER_TILE) in;

shared uint group_rays[FL_RENDER_WORKGROUP_SIZE];

void main() {
  uint px = frame.x0 + gl_GlobalInvocationID.x;
  uint py =
      frame.y0 + (push.tile_row_begin + gl_WorkGroupID.y) * FL_RENDER_TILE + gl_LocalInvocationID.y;
  uint slot = gl_WorkGroupID.z;
  uint rays = 0u;
  if (px < frame.x1 && py < frame.y1) {
    uint window_w = frame.x1 - frame.x0;
    uint window_h = frame.y1 - frame.y0;
    uint i = (slot * window_h + (py - frame.y0)) * window_w + (px - frame.x0);
    uint active_end = converged[(py - frame.y0) * window_w + (px - frame.x0)] != 0u
                          ? push.sample_begin
                          : push.sample_end;
    PixelAccum a = accum[i];
    float depth = a.count > 0u ? a.depth : FL_FLT_MAX;
    uint s = push.sample_begin + (slot + push.slots - push.sample_begin % push.slots) % push.slots;
    for (; s < active_end; s += push.slots) {
      PathSample ps = path_trace(px, py, frame.first_sample + s);
      rays += ps.rays;
      vec3 L = ps.radiance;
      if (any(isnan(L)) || any(isinf(L))) L = vec3(0.0f);
      L = film_radiance(L);
      a.sum += vec4(L, ps.alpha);
      a.sum_sq += L * L;
      if (a.count == 0u) a.shift = L;
      vec3 dev = L - a.shift;
      a.sum_dev += dev;
      a.sum_sq_dev += dev * dev;
      if (sample_is_class_a(frame.first_sample + s)) a.sum_class_a += L;
      a.albedo += ps.albedo;
      a.normal += ps.normal;
      depth = min(depth, ps.depth);
      a.count++;
    }
    a.depth = depth;
    accum[i] = a;
  }

  /* llvmpipe (lavapipe) ends every loop of an invocation group for good once
   * its loops have run 65535 iterations in all (gallivm's loop limiter), so a
   * cut path would pass for a finished one. A loop whose trip count the
   * compiler cannot know, run after the samples, is cut too: it tells. */
  uint probe = 0u;
  for (uint k = 0u; k < push.probe_iterations; k++) probe++;
  if (probe != push.probe_iterations) atomicAdd(counters.cut_short, 1u);

  /* The workgroup's rays into the 64-bit total: one atomic per workgroup. */
  group_rays[gl_LocalInvocationIndex] = rays;
  barrier();
  if (gl_LocalInvocationIndex == 0u) {
    uint total = 0u;
    for (uint k = 0u; k < FL_RENDER_WORKGROUP_SIZE; k++) total += group_rays[k];
    uint before = atomicAdd(counters.rays_lo, total);
    if (before + total < before) atomicAdd(counters.rays_hi, 1u);
  }
}
