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
#include "principled.h"
#include "textures.h"

#define FL_MATERIAL_DIFFUSE 0u    /* Lambertian: the paper's s = 0 */
#define FL_MATERIAL_LERP 1u       /* the paper's sampler, param = s */
#define FL_MATERIAL_GGX 2u        /* Blender's Glossy BSDF, param = roughness */
#define FL_MATERIAL_EMISSION 3u   /* emits only */
#define FL_MATERIAL_MIX 4u        /* Mix Shader: (1 - f) child_a + f child_b, f = param */
#define FL_MATERIAL_ADD 5u        /* Add Shader: child_a + child_b */
#define FL_MATERIAL_MEASURED 6u   /* a MERL table (measured.h) times the colour */
#define FL_MATERIAL_DIELECTRIC 7u /* Principled's specular layer over its diffuse base */
#define FL_MATERIAL_METAL 8u      /* Principled's metal: GGX with F82-Tint Fresnel */
#define FL_MATERIAL_KINDS(X)            \
  X(FL_MATERIAL_DIFFUSE, diffuse)       \
  X(FL_MATERIAL_LERP, lerp)             \
  X(FL_MATERIAL_GGX, ggx)               \
  X(FL_MATERIAL_EMISSION, emission)     \
  X(FL_MATERIAL_MIX, mix)               \
  X(FL_MATERIAL_ADD, add)               \
  X(FL_MATERIAL_MEASURED, measured)     \
  X(FL_MATERIAL_DIELECTRIC, dielectric) \
  X(FL_MATERIAL_METAL, metal)
/* Material.flags: Cycles' Multiscatter GGX energy compensation (GGX, DIELECTRIC, METAL);
 * the specular lobe is the Fast Lerp lobe at Material.smoothness (DIELECTRIC, METAL: the
 * "Glossy sampler" setting), weighted by the layer's albedo estimate. */
#define FL_MATERIAL_FLAG_MULTISCATTER 1u
#define FL_MATERIAL_FLAG_LERP 2u
/* Deepest MIX / ADD nesting resolved (materials.py checks it). */
#define FL_MATERIAL_MAX_DEPTH 32u

/* Fast Lerp's stratified pdf estimate (NEE) and the MIS proxy density. */
#define FL_LERP_ESTIMATE_NODES 2
#define FL_LERP_PROXY_NODES 4
/* Extra BSDF samples of direct light at the first vertex for s >= FL_LERP_PROBE_MIN_S. */
#define FL_LERP_DIRECT_PROBES 4u
#define FL_LERP_PROBE_MIN_S 0.3f

FL_NAMESPACE_BEGIN

/* A material's parameters at one shading point. */
struct MaterialParams {
  uint kind;
  vec3 color;      /* reflectance multiplier of the lobe; DIELECTRIC, METAL: base colour */
  float param;     /* s (LERP) or alpha = roughness^2 (GGX, DIELECTRIC, METAL) */
  vec3 emission;   /* W/(m^2 sr), both sides */
  uint normal_tex; /* the leaf's normal map (FL_NO_TEXTURE: none) */
  float normal_strength;
  float u_rest;     /* the selection uniform, remapped to a fresh one */
  vec3 tint;        /* DIELECTRIC: f0 = F0 * specular tint; METAL: the F82 tint */
  float ior;        /* DIELECTRIC: eta after Specular IOR Level */
  uint flags;       /* FL_MATERIAL_FLAG_* */
  float smoothness; /* the Fast Lerp s of FL_MATERIAL_FLAG_LERP */
  uint table;       /* MEASURED: its block in the measured pool */
};

/* A direction from material_sample: bsdf.h's BsdfSample with the colour in the
 * weight (f cos / pdf per channel) and FL_SAMPLE_GLOSSY when a glossy lobe drew it. */
struct MaterialSample {
  vec3 wi;
  float pdf;
  vec3 weight;
  uint flags;
};
#define FL_SAMPLE_GLOSSY 8u

/* A colour input: its texture's value times the stored colour (a Multiply
 * node's factor, 1 without one), or the stored colour alone. */
FL_FN vec3 material_color_input(FL_KG_DECL uint ref, vec2 uv, vec3 c) {
  return ref == FL_NO_TEXTURE ? c : texture_color(FL_KG ref, uv, c) * c;
}

/* A scalar input: its texture's value times the stored factor, or x alone. */
FL_FN float material_scalar_input(FL_KG_DECL uint ref, vec2 uv, float x) {
  return ref == FL_NO_TEXTURE ? x : texture_scalar(FL_KG ref, uv, x) * x;
}

/* Emitted radiance of material m at texture coordinates uv: its emission, times its
 * emission texture's colour where it has one (clamped at 0). */
FL_FN vec3 material_emission(FL_KG_DECL Material m, vec2 uv) {
  if (m.emission_tex == FL_NO_TEXTURE) return m.emission;
  return max(texture_color(FL_KG m.emission_tex, uv, vec3(1.0f)), vec3(0.0f)) * m.emission;
}

/* Texture coordinates of point y on triangle prim (0, 0 without a UV map): the
 * barycentrics of y's projection onto the triangle's plane. */
FL_FN vec2 triangle_uv_at(FL_KG_DECL uint prim, vec3 y) {
  if ((FL_FETCH(tri_material, prim) & FL_TRI_UV_BIT) == 0u) return vec2(0.0f, 0.0f);
  TriVerts tv = FL_FETCH(tri_verts, prim);
  vec3 p0 = fl_xyz(tv.v0);
  vec3 e1 = fl_xyz(tv.v1) - p0;
  vec3 e2 = fl_xyz(tv.v2) - p0;
  vec3 d = y - p0;
  float d00 = dot(e1, e1), d01 = dot(e1, e2), d11 = dot(e2, e2);
  float d20 = dot(d, e1), d21 = dot(d, e2);
  float det = d00 * d11 - d01 * d01;
  float b1 = det > 0.0f ? clamp((d11 * d20 - d01 * d21) / det, 0.0f, 1.0f) : 0.0f;
  float b2 = det > 0.0f ? clamp((d00 * d21 - d01 * d20) / det, 0.0f, 1.0f - b1) : 0.0f;
  TriUVs tu = FL_FETCH(tri_uvs, prim);
  vec2 t0 = vec2(tu.uv01.x, tu.uv01.y);
  vec2 t1 = vec2(tu.uv01.z, tu.uv01.w);
  vec2 t2 = vec2(tu.uv2.x, tu.uv2.y);
  float b0 = 1.0f - b1 - b2;
  return vec2(t0.x * b0 + t1.x * b1 + t2.x * b2, t0.y * b0 + t1.y * b1 + t2.y * b2);
}

/* Emitted radiance of triangle prim's material at its point y where its emission is
 * textured, else `constant` (NEE of an emissive triangle). */
FL_FN vec3 triangle_emission_at(FL_KG_DECL uint prim, vec3 y, vec3 constant) {
  Material m = FL_FETCH(materials, FL_FETCH(tri_material, prim) & FL_TRI_MATERIAL_MASK);
  if (m.emission_tex == FL_NO_TEXTURE) return constant;
  return material_emission(FL_KG m, triangle_uv_at(FL_KG prim, y));
}

/* The parameters of material m at texture coordinates uv: each input its
 * texture's value (times its factor) or its constant; GGX's roughness r becomes alpha = r^2, as
 * Blender's Glossy BSDF. MIX and ADD trees resolve to one leaf, picked with
 * u: a Mix Shader's child b with probability f (weight 1, the mix is exact
 * in expectation), an Add Shader's children with probability 1/2 each and
 * weight 2; u comes back remapped to a fresh uniform (u_rest) for the path's
 * next use. Emission is the tree's, precomputed by the packing (mix
 * factors of emitting children are constant), so it is never sampled. */
FL_FN MaterialParams material_resolve(FL_KG_DECL Material m, vec2 uv, float u) {
  MaterialParams mp;
  mp.emission = material_emission(FL_KG m, uv);
  float weight = 1.0f;
  for (uint depth = 0u; depth < FL_MATERIAL_MAX_DEPTH; depth++) {
    if (m.type != FL_MATERIAL_MIX && m.type != FL_MATERIAL_ADD) break;
    float f = 0.5f;
    if (m.type == FL_MATERIAL_MIX) {
      f = material_scalar_input(FL_KG m.param_tex, uv, m.param);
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
  mp.color = max(material_color_input(FL_KG m.color_tex, uv, m.color), vec3(0.0f)) * weight;
  mp.param = clamp(material_scalar_input(FL_KG m.param_tex, uv, m.param), 0.0f, 1.0f);
  if (!(mp.param >= 0.0f)) mp.param = 0.0f; /* NaN texel */
  if (m.type == FL_MATERIAL_GGX || m.type == FL_MATERIAL_DIELECTRIC || m.type == FL_MATERIAL_METAL)
    mp.param = mp.param * mp.param;
  mp.normal_tex = m.normal_tex;
  mp.normal_strength = m.normal_strength;
  mp.u_rest = u;
  mp.tint = m.tint;
  mp.ior = m.ior;
  mp.flags = m.flags;
  mp.smoothness = m.smoothness;
  mp.table = m.table;
  return mp;
}

FL_FN bool material_multiscatter(MaterialParams m) {
  return (m.flags & FL_MATERIAL_FLAG_MULTISCATTER) != 0u;
}

FL_FN bool material_lerp_specular(MaterialParams m) {
  return (m.flags & FL_MATERIAL_FLAG_LERP) != 0u;
}

/* The F82-Tint B of a METAL, whose f0 is the base colour clamped to [0, 1]. */
FL_FN vec3 material_metal_b(MaterialParams m) {
  vec3 f0 = min(m.color, vec3(1.0f));
  bool white = m.tint.x == 1.0f && m.tint.y == 1.0f && m.tint.z == 1.0f;
  return white ? vec3(0.0f) : fl_f82_tint_b(f0, min(m.tint, vec3(1.0f)));
}

/* The F82-Tint reflectance of a METAL at cosine c to the microfacet normal. */
FL_FN vec3 material_metal_fresnel(MaterialParams m, float c) {
  return fl_fresnel_f82(c, min(m.color, vec3(1.0f)), material_metal_b(m));
}

/* A METAL's factor on F82(h) * single-scattering GGX at mu = |wo.z| (principled.h). */
FL_FN vec3 material_metal_factor(MaterialParams m, float mu) {
  return principled_metal_factor(m.param, mu, min(m.color, vec3(1.0f)), material_metal_b(m),
                                 material_multiscatter(m));
}

/* The colour of a METAL's Fast Lerp lobe (albedo 1): F82 at mu times the energy of
 * (compensated) GGX there, E(mu) + Fms (1 - E(mu)). */
FL_FN vec3 material_metal_lerp_color(MaterialParams m, float mu, vec3 factor) {
  float e = 1.0f / (1.0f + ggx_missing_energy(sqrt(m.param), mu));
  return material_metal_fresnel(m, mu) * factor * e;
}

/* Probability of the specular lobe in a DIELECTRIC's lobe pick: its share of the
 * layers' albedo estimates (Cycles' sample weights). */
FL_FN float dielectric_specular_probability(MaterialParams m, PrincipledLayer l) {
  float a_s = (l.spec_albedo.x + l.spec_albedo.y + l.spec_albedo.z) * (1.0f / 3.0f);
  float a_d = (m.color.x + m.color.y + m.color.z) * (1.0f / 3.0f) * l.base_weight;
  return a_s + a_d > 0.0f ? a_s / (a_s + a_d) : 0.0f;
}

/* Fresnel of a DIELECTRIC's or METAL's specular lobe at cosine c to the microfacet normal. */
FL_FN vec3 material_fresnel(MaterialParams m, float c) {
  if (m.kind == FL_MATERIAL_METAL) return material_metal_fresnel(m, c);
  return fl_fresnel_principled(c, m.ior, m.tint);
}

/* f * cos(theta_i) of a specular lobe: GGX of alpha coloured by F(h) * factor, or the
 * Fast Lerp lobe coloured by lerp_color (an unbiased estimate for a uniform jitter;
 * nodes FL_LERP_ESTIMATE_NODES or, for MIS, FL_LERP_PROXY_NODES at jitter 1/2). */
FL_FN vec3 material_specular_eval(MaterialParams m, vec3 wo, vec3 wi, vec3 factor, vec3 lerp_color,
                                  float jitter) {
  if (material_lerp_specular(m))
    return lerp_color * bsdf_lerp_pdf_n(wo, wi, m.smoothness, FL_LERP_ESTIMATE_NODES, jitter);
  float f = bsdf_ggx_eval(wo, wi, m.param);
  if (!(f > 0.0f)) return vec3(0.0f);
  return material_fresnel(m, dot(wo, normalize(wo + wi))) * factor * f;
}

/* f * cos(theta_i) at local directions, the colour included (for LERP, and a
 * Fast Lerp specular lobe, an unbiased estimate when jitter is uniform in [0, 1)). */
FL_FN vec3 material_eval(FL_KG_DECL MaterialParams m, vec3 wo, vec3 wi, float jitter) {
  float mu = abs(wo.z);
  switch (m.kind) {
    case FL_MATERIAL_DIFFUSE:
      return m.color * bsdf_cosine_pdf(wi);
    case FL_MATERIAL_LERP:
      return m.color * bsdf_lerp_pdf_n(wo, wi, m.param, FL_LERP_ESTIMATE_NODES, jitter);
    case FL_MATERIAL_GGX: {
      vec3 factor = vec3(1.0f);
      if (material_multiscatter(m))
        factor = ggx_multiscatter_factor(sqrt(m.param), mu, max(m.color, vec3(0.0f)));
      return m.color * factor * bsdf_ggx_eval(wo, wi, m.param);
    }
    case FL_MATERIAL_DIELECTRIC: {
      PrincipledLayer l = principled_layer(m.param, mu, m.ior, m.tint, material_multiscatter(m));
      vec3 spec = material_specular_eval(m, wo, wi, l.spec_factor, l.spec_albedo, jitter);
      return m.color * (l.base_weight * bsdf_cosine_pdf(wi)) + spec;
    }
    case FL_MATERIAL_METAL: {
      vec3 factor = material_metal_factor(m, mu);
      vec3 lerp_color =
          material_lerp_specular(m) ? material_metal_lerp_color(m, mu, factor) : vec3(0.0f);
      return material_specular_eval(m, wo, wi, factor, lerp_color, jitter);
    }
    case FL_MATERIAL_MEASURED:
      return m.color * measured_color(FL_KG m.table, wo, wi) * measured_eval(FL_KG m.table, wo, wi);
    default:
      return vec3(0.0f);
  }
}

/* The part of material_eval from diffuse lobes (DIFFUSE, a DIELECTRIC's base): the
 * part Cycles' bump shadowing term weighs (shading.h, bump_shadowing). */
FL_FN vec3 material_eval_diffuse(MaterialParams m, vec3 wo, vec3 wi) {
  if (m.kind == FL_MATERIAL_DIFFUSE) return m.color * bsdf_cosine_pdf(wi);
  if (m.kind != FL_MATERIAL_DIELECTRIC) return vec3(0.0f);
  PrincipledLayer l = principled_layer(m.param, abs(wo.z), m.ior, m.tint, material_multiscatter(m));
  return m.color * (l.base_weight * bsdf_cosine_pdf(wi));
}

/* Density per steradian of a specular lobe (GGX, or the Fast Lerp proxy density). */
FL_FN float material_specular_pdf(MaterialParams m, vec3 wo, vec3 wi) {
  if (material_lerp_specular(m))
    return bsdf_lerp_pdf_n(wo, wi, m.smoothness, FL_LERP_PROXY_NODES, 0.5f);
  return bsdf_ggx_pdf(wo, wi, m.param);
}

/* Density per steradian that the MIS weights use for material_sample (a
 * DIELECTRIC's: the mixture of its lobes by the pick's probabilities). */
FL_FN float material_mis_pdf(FL_KG_DECL MaterialParams m, vec3 wo, vec3 wi) {
  switch (m.kind) {
    case FL_MATERIAL_DIFFUSE:
      return bsdf_cosine_pdf(wi);
    case FL_MATERIAL_LERP:
      return bsdf_lerp_pdf_n(wo, wi, m.param, FL_LERP_PROXY_NODES, 0.5f);
    case FL_MATERIAL_GGX:
      return bsdf_ggx_pdf(wo, wi, m.param);
    case FL_MATERIAL_DIELECTRIC: {
      PrincipledLayer l =
          principled_layer(m.param, abs(wo.z), m.ior, m.tint, material_multiscatter(m));
      float p = dielectric_specular_probability(m, l);
      float spec = p > 0.0f ? p * material_specular_pdf(m, wo, wi) : 0.0f;
      return spec + (1.0f - p) * bsdf_cosine_pdf(wi);
    }
    case FL_MATERIAL_METAL:
      return material_specular_pdf(m, wo, wi);
    case FL_MATERIAL_MEASURED:
      return measured_pdf(FL_KG m.table, wo, wi);
    default:
      return 0.0f;
  }
}

/* One direction of a specular lobe (GGX or Fast Lerp) coloured as material_specular_eval,
 * its weight divided by the probability `pick` that chose the lobe. */
FL_FN MaterialSample material_specular_sample(MaterialParams m, vec3 wo, vec3 u, float pick,
                                              vec3 factor, vec3 lerp_color) {
  MaterialSample ms;
  BsdfSample bs;
  if (material_lerp_specular(m)) {
    bs = bsdf_lerp_sample(wo, m.smoothness, vec3(u.y, u.z, u.x));
    ms.weight = lerp_color * (bs.weight / pick);
  } else {
    bs = bsdf_ggx_sample(wo, m.param, vec2(u.x, u.y));
    vec3 color = material_fresnel(m, dot(wo, normalize(wo + bs.wi))) * factor;
    ms.weight = color * (bs.weight / pick);
  }
  ms.wi = bs.wi;
  ms.pdf = bs.pdf * pick;
  ms.flags = bs.flags == FL_SAMPLE_ABSORBED ? bs.flags : (bs.flags | FL_SAMPLE_GLOSSY);
  return ms;
}

/* Extra BSDF samples of direct light the integrator draws at a path's first
 * vertex (FL_SAMPLER_MAX_PROBES at most). A Fast Lerp lobe puts much of its
 * mass in a near-mirror core that light sampling cannot serve (its density is
 * singular at the mirror direction), so under NEE much of a highlight's noise
 * is in the BSDF-sampled hits on the light. The extra samples trace a ray
 * only toward a light-sampled source (integrator.h's direct_probe), so they
 * are cheap: on the standard scene (96 px, 64 spp, 8 seeds, callgrind) four
 * of them give the sphere 0.67x (s = 0.3) and 0.53x (0.5) the variance for
 * about 10% more instructions per sample, and against three at s >= 0.7
 * 0.82-0.98x for 2-3%. */
FL_FN uint material_direct_probes(MaterialParams m) {
  return (m.kind == FL_MATERIAL_LERP && m.param >= FL_LERP_PROBE_MIN_S && m.param < 1.0f)
             ? FL_LERP_DIRECT_PROBES
             : 0u;
}

/* A direction from the material's lobe (bsdf.h's BsdfSample contract, the colour in
 * the weight) with the BSDF group's uniforms u. Under Sobol u.x is the
 * best-stratified dimension and (u.x, u.y) the best pair: GGX and the cosine take
 * the pair; Fast Lerp gives u.x to its lobe weight (its third uniform), which
 * decides how near the mirror a sample falls: on the standard scene that cut the
 * lobe's variance by 39-46% at s = 0.3-0.5 and 19% at s = 0.95 against u.z. A
 * DIELECTRIC picks its specular lobe with u.z (dielectric_specular_probability),
 * remapped to a fresh uniform, the weight divided by the pick's probability. */
FL_FN MaterialSample material_sample(FL_KG_DECL MaterialParams m, vec3 wo, vec3 u) {
  MaterialSample ms;
  ms.wi = vec3(0.0f, 0.0f, 1.0f);
  ms.pdf = 0.0f;
  ms.weight = vec3(0.0f);
  ms.flags = FL_SAMPLE_ABSORBED;
  switch (m.kind) {
    case FL_MATERIAL_DIFFUSE:
      ms.wi = bsdf_cosine_sample(u.x, u.y);
      ms.pdf = bsdf_cosine_pdf(ms.wi);
      ms.weight = m.color;
      ms.flags = FL_SAMPLE_REFLECT;
      break;
    case FL_MATERIAL_LERP: {
      BsdfSample bs = bsdf_lerp_sample(wo, m.param, vec3(u.y, u.z, u.x));
      ms.wi = bs.wi;
      ms.pdf = bs.pdf;
      ms.weight = m.color * bs.weight;
      ms.flags = m.param > 0.0f ? (bs.flags | FL_SAMPLE_GLOSSY) : bs.flags;
      break;
    }
    case FL_MATERIAL_GGX: {
      BsdfSample bs = bsdf_ggx_sample(wo, m.param, vec2(u.x, u.y));
      vec3 factor = vec3(1.0f);
      if (material_multiscatter(m))
        factor = ggx_multiscatter_factor(sqrt(m.param), abs(wo.z), max(m.color, vec3(0.0f)));
      ms.wi = bs.wi;
      ms.pdf = bs.pdf;
      ms.weight = m.color * factor * bs.weight;
      ms.flags = bs.flags == FL_SAMPLE_ABSORBED ? bs.flags : (bs.flags | FL_SAMPLE_GLOSSY);
      break;
    }
    case FL_MATERIAL_DIELECTRIC: {
      PrincipledLayer l =
          principled_layer(m.param, abs(wo.z), m.ior, m.tint, material_multiscatter(m));
      float p = dielectric_specular_probability(m, l);
      if (u.z < p) {
        vec3 v = vec3(u.x, u.y, min(u.z / p, 0.99999994f));
        ms = material_specular_sample(m, wo, v, p, l.spec_factor, l.spec_albedo);
      } else {
        bool flip = wo.z < 0.0f;
        vec3 d = bsdf_cosine_sample(u.x, u.y);
        ms.wi = fl_flip_z(d, flip);
        ms.pdf = (1.0f - p) * bsdf_cosine_pdf(d);
        ms.weight = m.color * (l.base_weight / (1.0f - p));
        ms.flags = FL_SAMPLE_REFLECT;
      }
      break;
    }
    case FL_MATERIAL_METAL: {
      float mu = abs(wo.z);
      vec3 factor = material_metal_factor(m, mu);
      vec3 lerp_color =
          material_lerp_specular(m) ? material_metal_lerp_color(m, mu, factor) : vec3(0.0f);
      ms = material_specular_sample(m, wo, u, 1.0f, factor, lerp_color);
      break;
    }
    case FL_MATERIAL_MEASURED: {
      BsdfSample bs = measured_sample(FL_KG m.table, wo, u);
      ms.wi = bs.wi;
      ms.pdf = bs.pdf;
      ms.weight = m.color * measured_color(FL_KG m.table, wo, bs.wi) * bs.weight;
      ms.flags = bs.flags == FL_SAMPLE_ABSORBED ? bs.flags : (bs.flags | FL_SAMPLE_GLOSSY);
      break;
    }
    default:
      break;
  }
  return ms;
}

/* Whether the lobe is a Dirac delta (no NEE possible). */
FL_FN bool material_is_delta(MaterialParams m) {
  bool lerp = material_lerp_specular(m);
  return (m.kind == FL_MATERIAL_LERP && m.param >= 1.0f) ||
         (m.kind == FL_MATERIAL_GGX && bsdf_ggx_is_singular(m.param)) ||
         (m.kind == FL_MATERIAL_METAL &&
          (lerp ? m.smoothness >= 1.0f : bsdf_ggx_is_singular(m.param)));
}

/* Whether the lobe reflects around the mirror direction (the shading
 * normal is then kept valid for specular reflection; a DIELECTRIC's diffuse
 * base shares the specular layer's normal). */
FL_FN bool material_is_specular(MaterialParams m) {
  return m.kind == FL_MATERIAL_GGX || m.kind == FL_MATERIAL_MEASURED ||
         m.kind == FL_MATERIAL_DIELECTRIC || m.kind == FL_MATERIAL_METAL ||
         (m.kind == FL_MATERIAL_LERP && m.param > 0.0f);
}

/* Whether the material reflects at all (EMISSION ends the path). */
FL_FN bool material_reflects(MaterialParams m) {
  return m.kind != FL_MATERIAL_EMISSION && m.kind != FL_MATERIAL_MIX && m.kind != FL_MATERIAL_ADD;
}

FL_NAMESPACE_END

#endif /* FASTLERP_MATERIALS_H */
