/* The environment light: an equirectangular image on the world (Blender's
 * Environment Texture behind a Background), rotated about Z (a Mapping
 * node), importance-sampled for next-event estimation from a piecewise-
 * constant table of luminance x sin(theta) (pbrt-v4's PiecewiseConstant2D,
 * Cycles' background map) and combined with BSDF sampling by MIS.
 *
 * The table (built by packing.py at up to 1024 x 512 cells) follows the GGX
 * tables at the head of the texel buffer (ggx_tables.h), as float bits: the marginal CDF over rows
 * (h + 1 values), the h conditional CDFs over columns (w + 1 each), then the table's density over
 * (u, v) (w h values, mean 1). Blender's mapping: u = 1/2 - atan2(y, x) / 2 pi,
 * v = 1 - theta / pi (row 0 at the bottom, v = 1 the zenith); a direction's
 * solid-angle density is p(u, v) / (2 pi^2 sin theta).
 *
 * Unlike the other light types it reads scene buffers (the image and the
 * table), so lights.h calls it outside the per-type switch, with kg. */
#ifndef FASTLERP_LIGHT_ENV_H
#define FASTLERP_LIGHT_ENV_H

#include "../common.h"
#include "../ggx_tables.h"
#include "../layout.h"
#include "../textures.h"
#include "common.h"

FL_NAMESPACE_BEGIN

FL_FN float env_table(FL_KG_DECL uint i) {
  return uintBitsToFloat(FL_FETCH(texels, FL_GGX_TABLES_WORDS + i));
}

/* (u, v) of world direction dir (unit) in the rotated map. */
FL_FN vec2 env_uv(Light l, vec3 dir) {
  float x = l.p.x * dir.x - l.p.y * dir.y;
  float y = l.p.y * dir.x + l.p.x * dir.y;
  return vec2(0.5f - atan(y, x) * (0.5f * FL_INV_PI),
              1.0f - acos(clamp(dir.z, -1.0f, 1.0f)) * FL_INV_PI);
}

/* Solid-angle density of env_light_sample toward unit dir. */
FL_FN float env_light_pdf(FL_KG_DECL Light l, vec3 dir) {
  float sin_theta = sqrt(max(0.0f, 1.0f - dir.z * dir.z));
  if (!(sin_theta > 0.0f)) return 0.0f;
  uint w = uint(l.u.x);
  uint h = uint(l.u.y);
  vec2 uv = env_uv(l, dir);
  uint i = min(uint(max(uv.x, 0.0f) * float(w)), w - 1u);
  uint j = min(uint(max(uv.y, 0.0f) * float(h)), h - 1u);
  float p = env_table(FL_KG(h + 1u) + h * (w + 1u) + j * w + i);
  return p / (2.0f * FL_PI * FL_PI * sin_theta);
}

/* Index k in [0, n) of the CDF cdf[base .. base + n] (cdf[base] = 0,
 * cdf[base + n] = 1) whose interval holds x, and x's place in it. */
FL_FN vec2 env_cdf_find(FL_KG_DECL uint base, uint n, float x) {
  uint lo = 0u;
  uint hi = n - 1u;
  while (lo < hi) {
    uint mid = (lo + hi + 1u) / 2u;
    if (env_table(FL_KG base + mid) <= x)
      lo = mid;
    else
      hi = mid - 1u;
  }
  float c0 = env_table(FL_KG base + lo);
  float c1 = env_table(FL_KG base + lo + 1u);
  float t = c1 > c0 ? (x - c0) / (c1 - c0) : 0.5f;
  return vec2(float(lo), clamp(t, 0.0f, 0.99999994f)); /* below 1: the cell stays k */
}

/* Radiance of the map along unit world direction dir (bilinear, repeating
 * as the Environment Texture's default extension), times the strength. */
FL_FN vec3 env_light_radiance(FL_KG_DECL Light l, vec3 dir) {
  vec2 uv = env_uv(l, dir);
  vec4 c = texture_image_lookup(FL_KG FL_FETCH(texture_images, l.index), 0u, uv.x, uv.y);
  return vec3(max(c.x, 0.0f), max(c.y, 0.0f), max(c.z, 0.0f)) * l.radiance;
}

/* A direction from the table with uniforms u, its radiance and density. */
FL_FN LightSample env_light_sample(FL_KG_DECL Light l, vec2 u) {
  LightSample ls = light_sample_none(vec3(0.0f, 0.0f, 1.0f));
  uint w = uint(l.u.x);
  uint h = uint(l.u.y);
  vec2 row = env_cdf_find(FL_KG 0u, h, u.x);
  uint j = uint(row.x);
  vec2 col = env_cdf_find(FL_KG(h + 1u) + j * (w + 1u), w, u.y);
  float uu = (col.x + col.y) / float(w);
  float vv = (row.x + row.y) / float(h);
  float phi = FL_PI - FL_TWO_PI * uu;
  float theta = FL_PI * (1.0f - vv);
  float sin_theta = sin(theta);
  vec3 d = vec3(sin_theta * cos(phi), sin_theta * sin(phi), cos(theta));
  /* back from the map's frame: rotate by -r */
  ls.wi = normalize(vec3(l.p.x * d.x + l.p.y * d.y, -l.p.y * d.x + l.p.x * d.y, d.z));
  float p = env_table(FL_KG(h + 1u) + h * (w + 1u) + j * w + uint(col.x));
  if (!(sin_theta > 0.0f) || !(p > 0.0f)) return ls;
  ls.pdf = p / (2.0f * FL_PI * FL_PI * sin_theta);
  ls.dist = FL_FLT_MAX;
  ls.radiance = env_light_radiance(FL_KG l, ls.wi);
  ls.valid = true;
  return ls;
}

FL_NAMESPACE_END

#endif /* FASTLERP_LIGHT_ENV_H */
