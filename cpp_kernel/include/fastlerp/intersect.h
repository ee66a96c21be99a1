/* Ray-scene intersection shared by both backends: watertight ray-triangle
 * tests and the traversal of the two-wide BVH of layout.h. */
#ifndef FASTLERP_INTERSECT_H
#define FASTLERP_INTERSECT_H

#include "common.h"
#include "layout.h"

#if defined(__cplusplus) && defined(__SSE2__)
#include <emmintrin.h>
#endif

#define FL_NO_HIT 0xffffffffu

FL_NAMESPACE_BEGIN

struct Hit {
  float t;
  uint prim; /* triangle in BVH order, FL_NO_HIT for a miss */
  float b1;  /* barycentric weight of v1 */
  float b2;  /* barycentric weight of v2 */
};

/* A ray prepared for the watertight test (Woop, Benthin and Wald 2013,
 * "Watertight Ray/Triangle Intersection", JCGT 2(1), section 3): the axes
 * kx, ky, kz that the shear maps to x, y, z (kz the dominant one), the shear
 * x' = a[kx] - sx a[kz], y' = a[ky] - sy a[kz], z' = sz a[kz] of a corner a
 * relative to org, org's permuted components, and the reciprocal direction
 * for the box slabs. */
struct TraceRay {
  vec3 org;
  vec3 inv_dir;
  vec3 org_k; /* org[kx], org[ky], org[kz] */
  int kx;
  int ky;
  int kz;
  float sx;
  float sy;
  float sz;
};

/* 1/d with zeros replaced by +-1e-20 so that slabs never produce NaN. */
FL_FN float fl_safe_inverse(float d) {
  return 1.0f / (abs(d) > 1e-20f ? d : (d >= 0.0f ? 1e-20f : -1e-20f));
}

FL_FN TraceRay trace_ray_make(vec3 org, vec3 dir) {
  vec3 ad = abs(dir);
  int kz = ad.x > ad.y ? (ad.x > ad.z ? 0 : 2) : (ad.y > ad.z ? 1 : 2);
  int kx = kz == 2 ? 0 : kz + 1;
  int ky = kx == 2 ? 0 : kx + 1;
  float dz = dir[kz];
  if (dz < 0.0f) { /* keep the winding: swap kx and ky */
    int tmp = kx;
    kx = ky;
    ky = tmp;
  }
  TraceRay r;
  r.org = org;
  r.inv_dir = vec3(fl_safe_inverse(dir.x), fl_safe_inverse(dir.y), fl_safe_inverse(dir.z));
  r.org_k = vec3(org[kx], org[ky], org[kz]);
  r.kx = kx;
  r.ky = ky;
  r.kz = kz;
  r.sx = dir[kx] / dz;
  r.sy = dir[ky] / dz;
  r.sz = 1.0f / dz;
  return r;
}

/* Watertight ray-triangle test on (tmin, tmax); edges count as inside, so a
 * ray through a shared edge hits at least one of the two triangles. */
FL_FN Hit triangle_intersect(TraceRay r, TriVerts tv, float tmin, float tmax, uint prim) {
  Hit h;
  h.prim = FL_NO_HIT;
  float az = tv.v0[r.kz] - r.org_k.z;
  float bz = tv.v1[r.kz] - r.org_k.z;
  float cz = tv.v2[r.kz] - r.org_k.z;
  float ax = (tv.v0[r.kx] - r.org_k.x) - r.sx * az;
  float ay = (tv.v0[r.ky] - r.org_k.y) - r.sy * az;
  float bx = (tv.v1[r.kx] - r.org_k.x) - r.sx * bz;
  float by = (tv.v1[r.ky] - r.org_k.y) - r.sy * bz;
  float cx = (tv.v2[r.kx] - r.org_k.x) - r.sx * cz;
  float cy = (tv.v2[r.ky] - r.org_k.y) - r.sy * cz;
  float u = cx * by - cy * bx;
  float v = ax * cy - ay * cx;
  float w = bx * ay - by * ax;
  if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return h;
  float det = u + v + w;
  if (det == 0.0f) return h;
  float t_scaled = u * (r.sz * az) + v * (r.sz * bz) + w * (r.sz * cz);
  if (det < 0.0f) {
    det = -det;
    t_scaled = -t_scaled;
  }
  if (!(t_scaled > tmin * det && t_scaled < tmax * det)) return h; /* NaN too */
  float inv_det = 1.0f / det;
  h.t = t_scaled * inv_det;
  h.b1 = abs(v) * inv_det;
  h.b2 = abs(w) * inv_det;
  h.prim = prim;
  return h;
}

/* Entry distance of the ray into a box on [tmin, tmax], or FL_FLT_MAX. The
 * far bound is widened by 2 gamma(3) as in pbrt-v4 (section 6.8) so that
 * rounding never culls a box the ray touches. */
FL_FN float box_entry(TraceRay r, vec3 lo, vec3 hi, float tmin, float tmax) {
  vec3 t0 = (lo - r.org) * r.inv_dir;
  vec3 t1 = (hi - r.org) * r.inv_dir;
  vec3 tn = min(t0, t1);
  vec3 tf = max(t0, t1);
  float t_near = max(max(tn.x, tn.y), max(tn.z, tmin));
  float t_far = min(min(tf.x, tf.y), min(tf.z, tmax)) * 1.0000004f;
  return t_near <= t_far ? t_near : FL_FLT_MAX;
}

/* best, or the closest hit among triangles [first, first + count) before it. */
FL_FN Hit leaf_intersect(FL_KG_DECL TraceRay r, uint first, uint count, float tmin, Hit best) {
  for (uint i = first; i < first + count; i++) {
    Hit h = triangle_intersect(r, FL_FETCH(tri_verts, i), tmin, best.t, i);
    if (h.prim != FL_NO_HIT) best = h;
  }
  return best;
}

/* (entry distance into child a, into child b) of node n, as box_entry, or
 * FL_FLT_MAX for a child that is missed or an unused slot. The SSE form
 * makes the same float operations in the same order, two boxes at once:
 * lanes (a_lo, a_hi, b_lo, b_hi) per axis. */
#if defined(__cplusplus) && defined(__SSE2__)
#define FL_BVH_NODE_REF const BvhNode &
inline vec2 node_entries(const BvhNode &n, const TraceRay &r, float tmin, float tmax) {
  __m128 x = _mm_loadu_ps(&n.a_lo.x);
  __m128 y = _mm_loadu_ps(&n.a_hi.x);
  __m128 z = _mm_loadu_ps(&n.b_lo.x);
  __m128 w = _mm_loadu_ps(&n.b_hi.x);
  _MM_TRANSPOSE4_PS(x, y, z, w); /* w: (a_index, a_count, b_index, b_count) */
  __m128 tx = _mm_mul_ps(_mm_sub_ps(x, _mm_set1_ps(r.org.x)), _mm_set1_ps(r.inv_dir.x));
  __m128 ty = _mm_mul_ps(_mm_sub_ps(y, _mm_set1_ps(r.org.y)), _mm_set1_ps(r.inv_dir.y));
  __m128 tz = _mm_mul_ps(_mm_sub_ps(z, _mm_set1_ps(r.org.z)), _mm_set1_ps(r.inv_dir.z));
  /* each lane's pair partner: (t1a, t0a, t1b, t0b) */
  __m128 px = _mm_shuffle_ps(tx, tx, _MM_SHUFFLE(2, 3, 0, 1));
  __m128 py = _mm_shuffle_ps(ty, ty, _MM_SHUFFLE(2, 3, 0, 1));
  __m128 pz = _mm_shuffle_ps(tz, tz, _MM_SHUFFLE(2, 3, 0, 1));
  /* _mm_min_ps(a, b) is a < b ? a : b, common.h's min; lanes 0 and 2 hold min(t0, t1) */
  __m128 t_near = _mm_max_ps(_mm_max_ps(_mm_min_ps(tx, px), _mm_min_ps(ty, py)),
                             _mm_max_ps(_mm_min_ps(tz, pz), _mm_set1_ps(tmin)));
  __m128 t_far = _mm_mul_ps(_mm_min_ps(_mm_min_ps(_mm_max_ps(tx, px), _mm_max_ps(ty, py)),
                                       _mm_min_ps(_mm_max_ps(tz, pz), _mm_set1_ps(tmax))),
                            _mm_set1_ps(1.0000004f));
  /* a slot is unused where its index and count are both 0 */
  __m128i zero = _mm_cmpeq_epi32(_mm_castps_si128(w), _mm_setzero_si128());
  __m128 unused =
      _mm_castsi128_ps(_mm_and_si128(zero, _mm_shuffle_epi32(zero, _MM_SHUFFLE(2, 3, 0, 1))));
  __m128 enter = _mm_andnot_ps(unused, _mm_cmple_ps(t_near, t_far));
  __m128 e = _mm_or_ps(_mm_and_ps(enter, t_near), _mm_andnot_ps(enter, _mm_set1_ps(FL_FLT_MAX)));
  return vec2(_mm_cvtss_f32(e), _mm_cvtss_f32(_mm_movehl_ps(e, e)));
}
#else
#define FL_BVH_NODE_REF BvhNode
FL_FN vec2 node_entries(BvhNode n, TraceRay r, float tmin, float tmax) {
  bool a_used = n.a_count > 0u || n.a_index > 0u;
  bool b_used = n.b_count > 0u || n.b_index > 0u;
  return vec2(a_used ? box_entry(r, n.a_lo, n.a_hi, tmin, tmax) : FL_FLT_MAX,
              b_used ? box_entry(r, n.b_lo, n.b_hi, tmin, tmax) : FL_FLT_MAX);
}
#endif

/* Closest triangle hit on (tmin, tmax); with any_hit the first hit found. */
FL_FN Hit scene_intersect(FL_KG_DECL vec3 org, vec3 dir, float tmin, float tmax, bool any_hit) {
  TraceRay r = trace_ray_make(org, dir);
  Hit best;
  best.t = tmax;
  best.prim = FL_NO_HIT;
  best.b1 = 0.0f;
  best.b2 = 0.0f;
  uint stack[FL_BVH_STACK_SIZE];
  int sp = 0;
  uint node = 0u;
  while (true) {
    FL_BVH_NODE_REF n = FL_FETCH(nodes, node);
    vec2 e = node_entries(n, r, tmin, best.t);
    float da = e.x;
    float db = e.y;
    if (da < FL_FLT_MAX && n.a_count > 0u) {
      best = leaf_intersect(FL_KG r, n.a_index, n.a_count, tmin, best);
      da = FL_FLT_MAX;
    }
    if (db < FL_FLT_MAX && n.b_count > 0u) {
      best = leaf_intersect(FL_KG r, n.b_index, n.b_count, tmin, best);
      db = FL_FLT_MAX;
    }
    if (any_hit && best.prim != FL_NO_HIT) return best;
    if (da < FL_FLT_MAX && db < FL_FLT_MAX) {
      bool a_first = da <= db;
      stack[sp] = a_first ? n.b_index : n.a_index;
      sp++;
      node = a_first ? n.a_index : n.b_index;
    } else if (da < FL_FLT_MAX) {
      node = n.a_index;
    } else if (db < FL_FLT_MAX) {
      node = n.b_index;
    } else {
      if (sp == 0) break;
      sp--;
      node = stack[sp];
    }
  }
  return best;
}

FL_NAMESPACE_END

#endif /* FASTLERP_INTERSECT_H */
