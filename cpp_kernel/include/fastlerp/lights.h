/* Lights: the one dispatch on Light.type over the per-type functions of
 * light/ (point.h, sun.h, area.h, triangle.h, world.h, env.h: the one that
 * reads scene buffers, called with kg beside the switch; their contract is at
 * the top of light/common.h), the light pick, and what next-event estimation
 * and multiple importance sampling call.
 *
 * The lights buffer holds, in order: the infinite lights (suns and the
 * world) [0, infinite_light_count), the other analytic lights (points,
 * areas) up to analytic_light_count, then the emissive triangles. A light is
 * picked by the power CDF (light_cdf, FL_LIGHT_SAMPLER_POWER) or, among the
 * bounded lights, by the light tree (light/tree.h, FL_LIGHT_SAMPLER_TREE);
 * either way each infinite light with a power gets the share of all bounded
 * lights together, as pbrt-v4's BVH light sampler does (a power for the
 * world would grow with the scene's size and starve the lights near the
 * shaded points). Every pdf returned here is per steradian of the direction
 * from the shading point and includes the probability of the pick; delta
 * lights return pdf 1 with `delta` set and their irradiance term as radiance.
 */
#ifndef FASTLERP_LIGHTS_H
#define FASTLERP_LIGHTS_H

#include "common.h"
#include "intersect.h"
#include "layout.h"
#include "light/area.h"
#include "light/common.h"
#include "light/env.h"
#include "light/point.h"
#include "light/sun.h"
#include "light/tree.h"
#include "light/triangle.h"
#include "light/world.h"
#include "materials.h"

FL_NAMESPACE_BEGIN

/* ---- per type: the one switch ------------------------------------------ */

/* Direction toward light l from x (tv: the triangle of a TRIANGLE light). */
FL_FN LightSample light_sample_type(Light l, TriVerts tv, vec3 x, vec2 u) {
  switch (l.type) {
    case FL_LIGHT_POINT:
      return point_light_sample(l, x, u);
    case FL_LIGHT_SUN:
      return sun_light_sample(l, u);
    case FL_LIGHT_AREA:
      return area_light_sample(l, x, u);
    case FL_LIGHT_TRIANGLE:
      return triangle_light_sample(l, tv, x, u);
    default:
      return world_light_sample(l, u);
  }
}

/* What a ray sees of analytic light l: points and areas along the ray,
 * suns and the world along an escaped ray (t = FL_FLT_MAX). */
FL_FN LightHit light_hit_type(Light l, vec3 org, vec3 dir) {
  switch (l.type) {
    case FL_LIGHT_POINT:
      return point_light_intersect(l, org, dir);
    case FL_LIGHT_SUN:
      return sun_light_eval(l, dir);
    case FL_LIGHT_AREA:
      return area_light_intersect(l, org, dir);
    case FL_LIGHT_WORLD:
      return world_light_eval(l, dir);
    default:
      return light_hit_none();
  }
}

/* What a ray sees of light l of any type but ENV (tv: the triangle of a
 * TRIANGLE light, hit from either side): light_hit_type, or the triangle's
 * hit with its sampling pdf and the material's constant radiance. */
FL_FN LightHit light_hit_one_type(Light l, TriVerts tv, vec3 org, vec3 dir) {
  if (l.type != FL_LIGHT_TRIANGLE) return light_hit_type(l, org, dir);
  LightHit h = light_hit_none();
  Hit th = triangle_intersect(trace_ray_make(org, dir), tv, 0.0f, FL_FLT_MAX, 0u);
  if (th.prim != FL_NO_HIT) {
    h.t = th.t;
    h.pdf = triangle_light_pdf(tv, org, dir, th.t);
    h.radiance = l.radiance;
  }
  return h;
}

/* Emitted power, the weight of the power CDF; 0 for an infinite light, which
 * prepare_scene gives its share (the file comment). */
FL_FN float light_power(Light l, TriVerts tv) {
  switch (l.type) {
    case FL_LIGHT_POINT:
      return point_light_power(l);
    case FL_LIGHT_AREA:
      return area_light_power(l);
    case FL_LIGHT_TRIANGLE:
      return triangle_light_power(l, tv);
    default:
      return 0.0f;
  }
}

/* Whether an infinite light takes a share of the picks: a sun and an
 * environment map do, a constant world does not (light/world.h). */
FL_FN bool light_is_sampled_infinite(Light l) {
  return l.type == FL_LIGHT_SUN || l.type == FL_LIGHT_ENV;
}

FL_FN bool light_is_infinite(Light l) {
  return l.type == FL_LIGHT_SUN || l.type == FL_LIGHT_WORLD || l.type == FL_LIGHT_ENV;
}

/* The light tree's bounds of a bounded light. */
FL_FN LightTreeNode light_bounds(Light l, TriVerts tv) {
  switch (l.type) {
    case FL_LIGHT_POINT:
      return point_light_bounds(l);
    case FL_LIGHT_AREA:
      return area_light_bounds(l);
    case FL_LIGHT_TRIANGLE:
      return triangle_light_bounds(l, tv);
    default:
      return light_bounds_none();
  }
}

/* ---- the pick ------------------------------------------------------------ */

/* Whether picks of bounded lights go through the tree (frame's light_sampler). */
FL_FN bool light_tree_in_use(FrameParams f) {
  return f.light_sampler == FL_LIGHT_SAMPLER_TREE && f.light_tree_nodes > 0u;
}

/* Index of the light whose CDF interval holds u * total (binary search). */
FL_FN uint light_cdf_pick(FL_KG_DECL float u) {
  float target = u * FL_FRAME.light_total;
  uint lo = 0u;
  uint hi = FL_FRAME.light_count - 1u;
  while (lo < hi) {
    uint mid = (lo + hi) / 2u;
    if (FL_FETCH(light_cdf, mid) > target)
      hi = mid;
    else
      lo = mid + 1u;
  }
  return lo;
}

/* Probability that light_cdf_pick chooses light i. */
FL_FN float light_cdf_pmf(FL_KG_DECL uint i) {
  float prev = i > 0u ? FL_FETCH(light_cdf, i - 1u) : 0.0f;
  return (FL_FETCH(light_cdf, i) - prev) / FL_FRAME.light_total;
}

/* Probability of the infinite lights together (the CDF's first entries). */
FL_FN float light_infinite_share(FL_KG_DECL uint k) {
  return k > 0u ? FL_FETCH(light_cdf, k - 1u) / FL_FRAME.light_total : 0.0f;
}

/* A light drawn with u for the shading point x with normal n, and its pmf. */
FL_FN LightPick light_pick(FL_KG_DECL vec3 x, vec3 n, float u) {
  LightPick pk;
  float p_inf = light_infinite_share(FL_KG FL_FRAME.infinite_light_count);
  if (!light_tree_in_use(FL_FRAME) || u < p_inf) {
    pk.index = light_cdf_pick(FL_KG u);
    pk.pmf = light_cdf_pmf(FL_KG pk.index);
    return pk;
  }
  pk = light_tree_pick(FL_KG x, n, min((u - p_inf) / (1.0f - p_inf), FL_ONE_MINUS_EPSILON));
  pk.pmf *= 1.0f - p_inf;
  return pk;
}

/* Probability that light_pick at (x, n) draws light i. */
FL_FN float light_pick_pmf(FL_KG_DECL uint i, vec3 x, vec3 n) {
  if (FL_FRAME.light_count == 0u) return 0.0f; /* nothing is light-sampled */
  if (!light_tree_in_use(FL_FRAME) || i < FL_FRAME.infinite_light_count)
    return light_cdf_pmf(FL_KG i);
  float p_inf = light_infinite_share(FL_KG FL_FRAME.infinite_light_count);
  return (1.0f - p_inf) * light_tree_pmf(FL_KG FL_FETCH(lights, i).tree_trail, x, n);
}

/* ---- what the integrator calls ------------------------------------------ */

/* A direction toward light i of the scene from x, sampled with u; its pdf
 * without the pick. */
FL_FN LightSample light_sample_one(FL_KG_DECL uint i, vec3 x, vec2 u) {
  Light l = FL_FETCH(lights, i);
  TriVerts tv = FL_FETCH(tri_verts, l.type == FL_LIGHT_TRIANGLE ? l.index : 0u);
  LightSample ls =
      l.type == FL_LIGHT_ENV ? env_light_sample(FL_KG l, u) : light_sample_type(l, tv, x, u);
  if (l.type == FL_LIGHT_TRIANGLE && ls.valid) /* a textured emission: its texel there */
    ls.radiance = triangle_emission_at(FL_KG l.index, x + ls.wi * ls.dist, ls.radiance);
  return ls;
}

/* NEE: a light picked with u.x and sampled with u.y, u.z from x, whose
 * shading normal is n. */
FL_FN LightSample light_sample(FL_KG_DECL vec3 x, vec3 n, vec3 u) {
  LightPick pk = light_pick(FL_KG x, n, u.x);
  if (pk.index == FL_NO_LIGHT || !(pk.pmf > 0.0f)) return light_sample_none(n);
  LightSample ls = light_sample_one(FL_KG pk.index, x, vec2(u.y, u.z));
  ls.pdf *= pk.pmf;
  ls.valid = ls.valid && ls.pdf > 0.0f && fl_luminance(ls.radiance) > 0.0f;
  return ls;
}

/* How a BSDF-sampled ray from a vertex weighs the light it finds: one of the
 * vertex's n_b BSDF samples of direct light (integrator.h's file comment). A
 * source that light sampling can draw in that direction (density > 0) gets
 * `share` (1 / n_b) of the power heuristic of `pdf` (n_b p) against light
 * sampling; one it never draws (the constant world, a light facing away)
 * gets `unsampled`: 1 for the path's own ray, 0 for the extra samples, so
 * that the weights of each source still sum to one (Veach 1997, 9.2.2).
 * Without use_mis (the camera ray, after a delta bounce, the paper's mode)
 * every source counts 1. */
struct BsdfRayMis {
  float pdf;
  float share;
  float unsampled;
  bool use_mis;
};

FL_FN BsdfRayMis bsdf_ray_mis(float pdf, float share, float unsampled, bool use_mis) {
  BsdfRayMis b;
  b.pdf = pdf;
  b.share = share;
  b.unsampled = unsampled;
  b.use_mis = use_mis;
  return b;
}

/* The weight of a source that light sampling draws with density light_pdf. */
FL_FN float bsdf_ray_weight(BsdfRayMis b, float light_pdf) {
  if (!b.use_mis) return 1.0f;
  return light_pdf > 0.0f ? b.share * fl_mis_power(b.pdf, light_pdf) : b.unsampled;
}

/* What a ray sees of light i of the scene: light_hit_one_type, or for an
 * environment map (which reads the scene's buffers) its texel and pdf. */
FL_FN LightHit light_hit_one(FL_KG_DECL uint i, vec3 org, vec3 dir) {
  Light l = FL_FETCH(lights, i);
  if (l.type != FL_LIGHT_ENV)
    return light_hit_one_type(l, FL_FETCH(tri_verts, l.type == FL_LIGHT_TRIANGLE ? l.index : 0u),
                              org, dir);
  LightHit h;
  h.t = FL_FLT_MAX;
  h.radiance = env_light_radiance(FL_KG l, dir);
  h.pdf = env_light_pdf(FL_KG l, dir);
  return h;
}

/* Light of analytic light i along the ray, weighted as light_intersect's. */
FL_FN vec3 light_intersect_one(FL_KG_DECL uint i, vec3 org, vec3 dir, vec3 n, float tmax,
                               BsdfRayMis mis, bool camera_ray) {
  Light l = FL_FETCH(lights, i);
  if (camera_ray && (l.flags & FL_LIGHT_FLAG_CAMERA) == 0u) return vec3(0.0f);
  LightHit h = light_hit_type(l, org, dir);
  if (!(h.t > 0.0f) || h.t >= tmax) return vec3(0.0f);
  float w = mis.use_mis ? bsdf_ray_weight(mis, h.pdf * light_pick_pmf(FL_KG i, org, n)) : 1.0f;
  return h.radiance * w;
}

/* The analytic lights (points, areas) that a ray from org meets before tmax:
 * their radiance weighted by `mis` against their sampling density at org
 * with normal n (Cycles' lights are transparent to rays), how many they are
 * and the farthest one's distance; camera rays see only lights flagged
 * FL_LIGHT_FLAG_CAMERA. With count_only the radiance is left 0 (no pick
 * densities evaluated). The light tree doubles as the lights' BVH: only the
 * lights whose boxes the ray enters are tested. */
struct LightsAlong {
  vec3 radiance;
  uint count;
  float t_far;
};

FL_FN LightsAlong lights_along(FL_KG_DECL vec3 org, vec3 dir, vec3 n, float tmax, BsdfRayMis mis,
                               bool camera_ray, bool count_only) {
  LightsAlong la;
  la.radiance = vec3(0.0f);
  la.count = 0u;
  la.t_far = 0.0f;
  if (FL_FRAME.light_tree_nodes == 0u) return la; /* no bounded light */
  TraceRay r = trace_ray_make(org, dir);
  uint stack[FL_LIGHT_TREE_MAX_DEPTH];
  int sp = 0;
  uint node = 0u;
  while (true) {
    LightTreeNode nd = FL_FETCH(light_tree, node);
    bool enter = (nd.flags & FL_LIGHT_TREE_ANALYTIC) != 0u &&
                 box_entry(r, nd.lo, nd.hi, 0.0f, tmax) < FL_FLT_MAX;
    if (enter && (nd.flags & FL_LIGHT_TREE_LEAF) != 0u) {
      if (count_only) {
        float t = light_hit_type(FL_FETCH(lights, nd.child), org, dir).t;
        if (t > 0.0f && t < tmax) {
          la.count++;
          la.t_far = max(la.t_far, t);
        }
      } else {
        la.radiance =
            la.radiance + light_intersect_one(FL_KG nd.child, org, dir, n, tmax, mis, camera_ray);
      }
    } else if (enter) {
      stack[sp] = nd.child;
      sp++;
      node = node + 1u;
      continue;
    }
    if (sp == 0) break;
    sp--;
    node = stack[sp];
  }
  return la;
}

/* Radiance that a ray from org collects from the points and areas in front
 * of the surface at tmax, weighted by `mis` (lights_along). */
FL_FN vec3 light_intersect(FL_KG_DECL vec3 org, vec3 dir, vec3 n, float tmax, BsdfRayMis mis,
                           bool camera_ray) {
  return lights_along(FL_KG org, dir, n, tmax, mis, camera_ray, false).radiance;
}

/* Radiance of the background along an escaped ray from org (world plus sun
 * disks), weighted by `mis` as light_intersect's. Camera rays see the world,
 * and the suns flagged FL_LIGHT_FLAG_CAMERA. */
FL_FN vec3 light_background(FL_KG_DECL vec3 org, vec3 dir, vec3 n, BsdfRayMis mis,
                            bool camera_ray) {
  vec3 sum = vec3(0.0f);
  for (uint i = 0u; i < FL_FRAME.infinite_light_count; i++) {
    Light l = FL_FETCH(lights, i);
    bool world = l.type == FL_LIGHT_WORLD || l.type == FL_LIGHT_ENV;
    if (camera_ray && !world && (l.flags & FL_LIGHT_FLAG_CAMERA) == 0u) continue;
    LightHit h = light_hit_one(FL_KG i, org, dir);
    if (!(h.t > 0.0f)) continue;
    float w = mis.use_mis ? bsdf_ray_weight(mis, h.pdf * light_pick_pmf(FL_KG i, org, n)) : 1.0f;
    sum = sum + h.radiance * w;
  }
  return sum;
}

/* Whether an escaped ray along dir can find light that light sampling draws:
 * some environment map, or the disk of a sun about dir. */
FL_FN bool light_background_sampled(FL_KG_DECL vec3 dir) {
  for (uint i = 0u; i < FL_FRAME.infinite_light_count; i++) {
    Light l = FL_FETCH(lights, i);
    if (l.type == FL_LIGHT_ENV || (l.type == FL_LIGHT_SUN && sun_light_eval(l, dir).t > 0.0f))
      return true;
  }
  return false;
}

/* MIS density of light sampling for a ray from org (normal n) that hits the
 * emissive triangle prim at t; 0 where the triangle is not a light. */
FL_FN float light_emitter_pdf(FL_KG_DECL uint prim, vec3 org, vec3 n, vec3 dir, float t) {
  uint i = FL_FETCH(tri_light, prim);
  if (i == FL_NO_LIGHT || FL_FRAME.light_count == 0u) return 0.0f;
  return triangle_light_pdf(FL_FETCH(tri_verts, prim), org, dir, t) *
         light_pick_pmf(FL_KG i, org, n);
}

FL_NAMESPACE_END

#endif /* FASTLERP_LIGHTS_H */
