/* The material registry: one id space, one switch.
 *
 * A material kind is an FL_MATERIAL_* id and one entry of FL_MATERIAL_KINDS
 * (its Python name: fastlerp_kernel/materials.py holds the checking and
 * packing table keyed by these names and asserts the two agree). At a hit,
 * material_resolve turns the stored Material into the MaterialParams of that
 * point; the BSDF functions below switch once on the kind, under bsdf.h's
 * contract (local frame, wo and wi away from the surface, solid angle).
 * Adding a kind: an id, a KINDS entry, its cases here, its row in materials.py.
 */
#ifndef FASTLERP_MATERIALS_H
#define FASTLERP_MATERIALS_H

#include "bsdf.h"
#include "common.h"
#include "layout.h"
#include "measured.h"
#include "textures.h"

#define FL_MATERIAL_DIFFUSE 0u  /* Lambertian: the paper's s = 0 */
#define FL_MATERIAL_LERP 1u     /* the paper's sampler, param = s */
#define FL_MATERIAL_GGX 2u      /* Blender's Glossy BSDF, param = roughness */
#define FL_MATERIAL_EMISSION 3u /* emits only */
#define FL_MATERIAL_MIX 4u      /* Mix Shader: (1 - f) child_a + f child_b, f = param */
#define FL_MATERIAL_ADD 5u      /* Add Shader: child_a + child_b */
#define FL_MATERIAL_MEASURED 6u /* a MERL table (measured.h) times the colour */
#define FL_MATERIAL_KINDS(X)        \
  X(FL_MATERIAL_DIFFUSE, diffuse)   \
  X(FL_MATERIAL_LERP, lerp)         \
  X(FL_MATERIAL_GGX, ggx)           \
  X(FL_MATERIAL_EMISSION, emission) \
  X(FL_MATERIAL_MIX, mix)           \
  X(FL_MATERIAL_ADD, add)           \
  X(FL_MATERIAL_MEASURED, measured)
/* Deepest MIX / ADD nesting resolved (materials.py checks it). */
#define FL_MATERIAL_MAX_DEPTH 32u

/* Fast Lerp's stratified pdf estimate (NEE) and the MIS proxy density. */
#define FL_LERP_ESTIMATE_NODES 2
#define FL_LERP_PROXY_NODES 4
/* Extra BSDF samples of direct light at the first vertex for s >= FL_LERP_PROBE_MIN_S. */
#define FL_LERP_DIRECT_PROBES 3u
#define FL_LERP_PROBE_MIN_S 0.7f

FL_NAMESPACE_BEGIN

/* A material's parameters at one shading point. */
struct MaterialParams {
  uint kind;
  vec3 color;      /* reflectance multiplier of the lobe */
  float param;     /* s (LERP) or alpha (GGX) */
  vec3 emission;   /* W/(m^2 sr), both sides */
  uint normal_tex; /* the leaf's normal map (FL_NO_TEXTURE: none) */
  float normal_strength;
  float u_rest; /* the selection uniform, remapped to a fresh one */
  uint table;   /* MEASURED: its block in the measured pool */
};

/* The parameters of material m at texture coordinates uv: each input its
 * texture's value or its constant; GGX's roughness r becomes alpha = r^2, as
 * Blender's Glossy BSDF. MIX and ADD trees resolve to one leaf, picked with
 * u: a Mix Shader's child b with probability f (weight 1, the mix is exact
 * in expectation), an Add Shader's children with probability 1/2 each and
 * weight 2; u comes back remapped to a fresh uniform (u_rest) for the path's
 * next use. Emission is the tree's, precomputed by the packing (mix
 * factors of emitting children are constant), so it is never sampled. */
FL_FN MaterialParams material_resolve(FL_KG_DECL Material m, vec2 uv, float u) {
  MaterialParams mp;
  mp.emission = m.emission;
  float weight = 1.0f;
  for (uint depth = 0u; depth < FL_MATERIAL_MAX_DEPTH; depth++) {
    if (m.type != FL_MATERIAL_MIX && m.type != FL_MATERIAL_ADD) break;
    float f = 0.5f;
    if (m.type == FL_MATERIAL_MIX) {
      f = texture_scalar(FL_KG m.param_tex, uv, m.param);
      f = f >= 0.0f ? min(f, 1.0f) : 0.0f; /* NaN: 0 */
    } else {
      weight = weight * 2.0f;
    }
    uint next;
    if (u < f) {
      next = m.child_b;
      u = u / f;
    } else {
      next = m.child_a;
      u = f < 1.0f ? (u - f) / (1.0f - f) : 0.0f;
    }
    u = min(u, 0.99999994f);
    m = FL_FETCH(materials, next);
  }
  mp.kind = m.type;
  mp.color = max(texture_color(FL_KG m.color_tex, uv, m.color), vec3(0.0f)) * weight;
  mp.param = clamp(texture_scalar(FL_KG m.param_tex, uv, m.param), 0.0f, 1.0f);
  if (!(mp.param >= 0.0f)) mp.param = 0.0f; /* NaN texel */
  if (m.type == FL_MATERIAL_GGX) mp.param = mp.param * mp.param;
  mp.normal_tex = m.normal_tex;
  mp.normal_strength = m.normal_strength;
  mp.u_rest = u;
  mp.table = m.table;
  return mp;
}

/* f * cos(theta_i) at local directions (achromatic; for LERP an unbiased
 * estimate when jitter is uniform in [0, 1)). */
FL_FN float material_eval(FL_KG_DECL MaterialParams m, vec3 wo, vec3 wi, float jitter) {
  switch (m.kind) {
    case FL_MATERIAL_DIFFUSE:
      return bsdf_cosine_pdf(wi);
    case FL_MATERIAL_LERP:
      return bsdf_lerp_pdf_n(wo, wi, m.param, FL_LERP_ESTIMATE_NODES, jitter);
    case FL_MATERIAL_GGX:
      return bsdf_ggx_eval(wo, wi, m.param);
    case FL_MATERIAL_MEASURED:
      return measured_eval(FL_KG m.table, wo, wi);
    default:
      return 0.0f;
  }
}

/* Density per steradian that the MIS weights use for material_sample. */
FL_FN float material_mis_pdf(FL_KG_DECL MaterialParams m, vec3 wo, vec3 wi) {
  switch (m.kind) {
    case FL_MATERIAL_DIFFUSE:
      return bsdf_cosine_pdf(wi);
    case FL_MATERIAL_LERP:
      return bsdf_lerp_pdf_n(wo, wi, m.param, FL_LERP_PROXY_NODES, 0.5f);
    case FL_MATERIAL_GGX:
      return bsdf_ggx_pdf(wo, wi, m.param);
    case FL_MATERIAL_MEASURED:
      return measured_pdf(FL_KG m.table, wo, wi);
    default:
      return 0.0f;
  }
}

/* A direction from the material's lobe (bsdf.h's BsdfSample contract) with
 * the BSDF group's uniforms u. Under Sobol u.x is the best-stratified
 * dimension and (u.x, u.y) the best pair: GGX and the cosine take the pair;
 * Fast Lerp gives u.x to its lobe weight (its third uniform), which decides
 * how near the mirror a sample falls: on the standard scene that cut the
 * lobe's variance by 39-46% at s = 0.3-0.5 and 19% at s = 0.95 against u.z. */
FL_FN BsdfSample material_sample(FL_KG_DECL MaterialParams m, vec3 wo, vec3 u) {
  BsdfSample bs;
  switch (m.kind) {
    case FL_MATERIAL_DIFFUSE:
      bs.wi = bsdf_cosine_sample(u.x, u.y);
      bs.pdf = bsdf_cosine_pdf(bs.wi);
      bs.weight = 1.0f;
      bs.flags = FL_SAMPLE_REFLECT;
      break;
    case FL_MATERIAL_LERP:
      bs = bsdf_lerp_sample(wo, m.param, vec3(u.y, u.z, u.x));
      break;
    case FL_MATERIAL_GGX:
      bs = bsdf_ggx_sample(wo, m.param, vec2(u.x, u.y));
      break;
    case FL_MATERIAL_MEASURED:
      bs = measured_sample(FL_KG m.table, wo, u);
      break;
    default:
      bs.wi = vec3(0.0f, 0.0f, 1.0f);
      bs.pdf = 0.0f;
      bs.weight = 0.0f;
      bs.flags = FL_SAMPLE_ABSORBED;
      break;
  }
  return bs;
}

/* Extra BSDF samples of direct light the integrator draws at a path's first
 * vertex (FL_SAMPLER_MAX_PROBES at most). A Fast Lerp lobe at s >= 0.7 puts
 * most of its mass in a near-mirror core that light sampling cannot serve
 * (its density is singular at the mirror direction), so under NEE nearly all
 * of a highlight's noise is in the BSDF-sampled hits on the light: on the
 * standard scene (96 px, 64 spp) three extra samples cut the sphere's variance
 * 44-61% at s = 0.7-0.95 for about 35% more time per sample. */
FL_FN uint material_direct_probes(MaterialParams m) {
  return (m.kind == FL_MATERIAL_LERP && m.param >= FL_LERP_PROBE_MIN_S && m.param < 1.0f)
             ? FL_LERP_DIRECT_PROBES
             : 0u;
}

/* The colour that multiplies material_eval and a sample's weight at (wo, wi):
 * the material's, times the table's chromaticity for MEASURED. */
FL_FN vec3 material_color(FL_KG_DECL MaterialParams m, vec3 wo, vec3 wi) {
  if (m.kind == FL_MATERIAL_MEASURED) return m.color * measured_color(FL_KG m.table, wo, wi);
  return m.color;
}

/* Whether the lobe is a Dirac delta (no NEE possible). */
FL_FN bool material_is_delta(MaterialParams m) {
  return (m.kind == FL_MATERIAL_LERP && m.param >= 1.0f) ||
         (m.kind == FL_MATERIAL_GGX && bsdf_ggx_is_singular(m.param));
}

/* Whether the lobe reflects around the mirror direction (the shading
 * normal is then kept valid for specular reflection). */
FL_FN bool material_is_specular(MaterialParams m) {
  return m.kind == FL_MATERIAL_GGX || m.kind == FL_MATERIAL_MEASURED ||
         (m.kind == FL_MATERIAL_LERP && m.param > 0.0f);
}

/* Whether the material reflects at all (EMISSION ends the path). */
FL_FN bool material_reflects(MaterialParams m) {
  return m.kind != FL_MATERIAL_EMISSION && m.kind != FL_MATERIAL_MIX && m.kind != FL_MATERIAL_ADD;
}

FL_NAMESPACE_END

#endif /* FASTLERP_MATERIALS_H */
