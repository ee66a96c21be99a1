/* The light records of the light API (PreparedScene.light_records on the CPU,
 * light_parity.comp on a Vulkan device): the one place that maps a query to
 * the functions of lights.h, so that both backends answer it with the same
 * code and the records compare one to one. */

#ifndef FASTLERP_LIGHT_API_H
#define FASTLERP_LIGHT_API_H

#include "common.h"
#include "layout.h"
#include "lights.h"

/* LightParityPush.op: what light_record computes from a LightQuery q. */
#define FL_LIGHT_OP_SAMPLE 0u     /* light_sample(x, n, v) and light_pick(x, n, v.x) */
#define FL_LIGHT_OP_SAMPLE_ONE 1u /* light_sample_one(light, x, v.xy) */
#define FL_LIGHT_OP_PICK 2u       /* light_pick(x, n, v.x) */
#define FL_LIGHT_OP_PICK_PMF 3u   /* light_pick_pmf(light, x, n) */
#define FL_LIGHT_OP_HIT_ONE 4u    /* light_hit_one(light, x, v) */
#define FL_LIGHT_OP_INTERSECT 5u  /* light_intersect(x, v, n, tmax, bsdf_pdf, flags) */
#define FL_LIGHT_OP_BACKGROUND 6u /* light_background(x, v, n, bsdf_pdf, flags) */
#define FL_LIGHT_OP_COUNT 7u

/* LightQuery.flags. */
#define FL_LIGHT_QUERY_MIS 1u    /* use_mis of light_intersect, light_background */
#define FL_LIGHT_QUERY_CAMERA 2u /* camera_ray of the same */

FL_NAMESPACE_BEGIN

FL_FN LightRecord light_record_none() {
  LightRecord r;
  r.wi = vec3(0.0f);
  r.dist = 0.0f;
  r.radiance = vec3(0.0f);
  r.pdf = 0.0f;
  r.valid = 0u;
  r.delta = 0u;
  r.index = FL_NO_LIGHT;
  r.pmf = 0.0f;
  r.pmf_of_index = 0.0f;
  r.reserved0 = 0u;
  r.reserved1 = 0u;
  r.reserved2 = 0u;
  return r;
}

/* r with the fields of a LightSample. */
FL_FN LightRecord light_record_set_sample(LightRecord r, LightSample ls) {
  r.wi = ls.wi;
  r.dist = ls.dist;
  r.radiance = ls.radiance;
  r.pdf = ls.pdf;
  r.valid = ls.valid ? 1u : 0u;
  r.delta = ls.delta ? 1u : 0u;
  return r;
}

/* r with the fields of a LightHit (t in dist). */
FL_FN LightRecord light_record_set_hit(LightRecord r, LightHit h) {
  r.dist = h.t;
  r.pdf = h.pdf;
  r.radiance = h.radiance;
  return r;
}

/* r with light_pick at (x, n) with u (none without lights to pick), its pmf
 * and light_pick_pmf of the light drawn. */
FL_FN LightRecord light_record_set_pick(FL_KG_DECL LightRecord r, vec3 x, vec3 n, float u) {
  if (FL_FRAME.light_count == 0u) return r;
  LightPick pk = light_pick(FL_KG x, n, u);
  r.index = pk.index;
  r.pmf = pk.pmf;
  r.pmf_of_index = pk.index == FL_NO_LIGHT ? 0.0f : light_pick_pmf(FL_KG pk.index, x, n);
  return r;
}

/* The answer to query q under op (FL_LIGHT_OP_*); q.light must be a light of
 * the scene for the ops on one light. */
FL_FN LightRecord light_record(FL_KG_DECL uint op, LightQuery q) {
  LightRecord r = light_record_none();
  /* the path's own BSDF ray: every source at share 1, one light sampling never draws at 1 */
  BsdfRayMis mis = bsdf_ray_mis(q.bsdf_pdf, 1.0f, 1.0f, (q.flags & FL_LIGHT_QUERY_MIS) != 0u);
  bool camera = (q.flags & FL_LIGHT_QUERY_CAMERA) != 0u;
  switch (op) {
    case FL_LIGHT_OP_SAMPLE:
      r = light_record_set_pick(FL_KG r, q.x, q.n, q.v.x);
      if (FL_FRAME.light_count > 0u)
        r = light_record_set_sample(r, light_sample(FL_KG q.x, q.n, q.v));
      else
        r = light_record_set_sample(r, light_sample_none(q.n));
      break;
    case FL_LIGHT_OP_SAMPLE_ONE:
      r = light_record_set_sample(r, light_sample_one(FL_KG q.light, q.x, vec2(q.v.x, q.v.y)));
      break;
    case FL_LIGHT_OP_PICK:
      r = light_record_set_pick(FL_KG r, q.x, q.n, q.v.x);
      break;
    case FL_LIGHT_OP_PICK_PMF:
      r.index = q.light;
      r.pmf = light_pick_pmf(FL_KG q.light, q.x, q.n);
      break;
    case FL_LIGHT_OP_HIT_ONE:
      r = light_record_set_hit(r, light_hit_one(FL_KG q.light, q.x, q.v));
      break;
    case FL_LIGHT_OP_INTERSECT:
      r.radiance = light_intersect(FL_KG q.x, q.v, q.n, q.tmax, mis, camera);
      break;
    default:
      r.radiance = light_background(FL_KG q.x, q.v, q.n, mis, camera);
      break;
  }
  return r;
}

FL_NAMESPACE_END

#endif /* FASTLERP_LIGHT_API_H */
