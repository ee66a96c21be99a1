/* Cycles' microfacet Fresnel models, its GGX energy compensation and the
 * Principled BSDF's layers (C++ and GLSL compile this file).
 *
 * Everything here follows Cycles 4.x: kernel/closure/bsdf_util.h (Fresnel),
 * kernel/closure/bsdf_microfacet.h (microfacet_fresnel, the generalized Schlick
 * remap, F82-Tint, microfacet_ggx_preserve_energy, bsdf_microfacet_estimate_albedo)
 * and kernel/svm/closure.h's Principled case (metallic, specular layer over the
 * diffuse base, closure_layering_weight). Directions are bsdf.h's local frame,
 * on the upper side (materials.h mirrors them first); "rough" is Cycles'
 * sqrt(sqrt(alpha_x alpha_y)) = sqrt(alpha), the tables' axis (ggx_tables.h).
 *
 * Multiscatter GGX (Cycles 4.x; Kulla and Conty 2017, "Revisiting Physically Based
 * Shading at Imageworks", appendix): single scattering times
 *   1 + Fms (1 - E(mu)) / E(mu),  Fms = Fss E_avg / (1 - Fss (1 - E_avg)),
 * E the directional albedo, E_avg its cosine-weighted mean and Fss the average
 * Fresnel: white-furnace exact up to the tables' interpolation.
 */
#ifndef FASTLERP_PRINCIPLED_H
#define FASTLERP_PRINCIPLED_H

#include "bsdf.h"
#include "common.h"
#include "ggx_tables.h"

FL_NAMESPACE_BEGIN

/* ---- Cycles' lookup_table_read, on fl_ggx_tables ------------------------ */

/* Word i of the GGX tables: C++'s constant array; in the Vulkan shader the same words
 * at the head of the texel pool (the packing puts _core.GGX_TABLES there). */
#ifdef __cplusplus
FL_FN float fl_ggx_table(int i) { return fl_ggx_tables[i]; }
#else
float fl_ggx_table(int i) { return uintBitsToFloat(texels[i]); }
#endif

/* Linear interpolation of `size` nodes at i / (size - 1) from `offset`; x clamped to [0, 1]. */
FL_FN float fl_table_read(float x, int offset, int size) {
  x = x >= 0.0f ? min(x, 1.0f) * float(size - 1) : 0.0f; /* NaN: 0 */
  int index = min(int(x), size - 1);
  int nindex = min(index + 1, size - 1);
  float t = x - float(index);
  float d0 = fl_ggx_table(index + offset);
  if (t == 0.0f) return d0;
  return (1.0f - t) * d0 + t * fl_ggx_table(nindex + offset);
}

/* The 2D table [y][x] of xsize x ysize nodes, bilinear. */
FL_FN float fl_table_read_2d(float x, float y, int offset, int xsize, int ysize) {
  y = y >= 0.0f ? min(y, 1.0f) * float(ysize - 1) : 0.0f;
  int index = min(int(y), ysize - 1);
  int nindex = min(index + 1, ysize - 1);
  float t = y - float(index);
  float d0 = fl_table_read(x, offset + xsize * index, xsize);
  if (t == 0.0f) return d0;
  return (1.0f - t) * d0 + t * fl_table_read(x, offset + xsize * nindex, xsize);
}

/* The 3D table [z][y][x] of n^3 nodes, trilinear. */
FL_FN float fl_table_read_3d(float x, float y, float z, int offset, int n) {
  z = z >= 0.0f ? min(z, 1.0f) * float(n - 1) : 0.0f;
  int index = min(int(z), n - 1);
  int nindex = min(index + 1, n - 1);
  float t = z - float(index);
  float d0 = fl_table_read_2d(x, y, offset + n * n * index, n, n);
  if (t == 0.0f) return d0;
  return (1.0f - t) * d0 + t * fl_table_read_2d(x, y, offset + n * n * nindex, n, n);
}

/* ---- Fresnel (bsdf_util.h) ---------------------------------------------- */

/* Unpolarised dielectric reflectance at cosine c, relative IOR eta (fresnel_dielectric_cos). */
FL_FN float fl_fresnel_dielectric(float c, float eta) {
  c = abs(c);
  float g = eta * eta - 1.0f + c * c;
  if (!(g > 0.0f)) return 1.0f; /* total internal reflection */
  g = sqrt(g);
  float a = (g - c) / (g + c);
  float b = (c * (g + c) - 1.0f) / (c * (g - c) + 1.0f);
  return 0.5f * a * a * (1.0f + b * b);
}

/* Reflectance at normal incidence of IOR ior (F0_from_ior). */
FL_FN float fl_f0_from_ior(float ior) {
  float r = (ior - 1.0f) / (ior + 1.0f);
  return r * r;
}

/* Cosine-weighted mean of the dielectric Fresnel, Kulla and Conty's fit (fresnel_dielectric_Fss).
 */
FL_FN float fl_fresnel_dielectric_fss(float eta) {
  if (eta < 1.0f) return 0.997118f + eta * (0.1014f - eta * (0.965241f + eta * 0.130607f));
  return (eta - 1.0f) / (4.08567f + 1.00071f * eta);
}

/* (x - a) / (b - a) clamped to [0, 1] (saturatef(inverse_lerp)). */
FL_FN float fl_unit_lerp_of(float a, float b, float x) {
  float t = (x - a) / (b - a);
  return t >= 0.0f ? min(t, 1.0f) : 0.0f;
}

/* Principled's dielectric Fresnel: the real curve at eta remapped from F0_real..1 to
 * f0..1 (generalized Schlick with a negative exponent), per channel of f0. */
FL_FN vec3 fl_fresnel_principled(float c, float eta, vec3 f0) {
  float s = fl_unit_lerp_of(fl_f0_from_ior(eta), 1.0f, fl_fresnel_dielectric(c, eta));
  return mix(f0, vec3(1.0f), s);
}

/* The B of F82-Tint for f0 and the tint at ~82 degrees (fresnel_f82tint_B). */
FL_FN vec3 fl_f82_tint_b(vec3 f0, vec3 tint) {
  float f = 6.0f / 7.0f;
  float f5 = f * f * f * f * f;
  return mix(f0, vec3(1.0f), f5) * (7.0f / (f5 * f)) * (vec3(1.0f) - tint);
}

/* F82-Tint reflectance at cosine c (Kutz et al., "Novel aspects of the Adobe Standard
 * Material"; fresnel_f82), clamped to [0, 1]. */
FL_FN vec3 fl_fresnel_f82(float c, vec3 f0, vec3 b) {
  float s = clamp(1.0f - c, 0.0f, 1.0f);
  float s5 = s * s * s * s * s;
  vec3 f = mix(f0, vec3(1.0f), s5) - b * (c * s5 * s);
  return min(max(f, vec3(0.0f)), vec3(1.0f));
}

/* Cosine-weighted mean of F82-Tint (fresnel_f82_Fss). */
FL_FN vec3 fl_f82_fss(vec3 f0, vec3 b) {
  return mix(f0, vec3(1.0f), 1.0f / 21.0f) - b * (1.0f / 126.0f);
}

/* ---- energy compensation (microfacet_ggx_preserve_energy) --------------- */

/* (1 - E) / E: the energy single-scattering GGX misses, relative to what it keeps. */
FL_FN float ggx_missing_energy(float rough, float mu) {
  float e = fl_table_read_2d(rough, mu, FL_TABLE_GGX_E, FL_GGX_E_SIZE, FL_GGX_E_SIZE);
  return (1.0f - e) / e;
}

/* The factor 1 + Fms (1 - E) / E on single-scattering GGX for the mean Fresnel fss. */
FL_FN vec3 ggx_multiscatter_factor(float rough, float mu, vec3 fss) {
  float e_avg = fl_table_read(rough, FL_TABLE_GGX_EAVG, FL_GGX_E_SIZE);
  vec3 denom = max(vec3(1.0f) - fss * (1.0f - e_avg), vec3(1e-6f));
  vec3 fms = fss * e_avg / denom;
  return vec3(1.0f) + fms * ggx_missing_energy(rough, mu);
}

/* ---- the Principled specular layer over its diffuse base ----------------
 * With the metallic pick done (materials.h), Principled's dielectric part at a
 * point is the specular GGX lobe with f0 = F0 * specular tint over the base colour
 * weighted by closure_layering_weight: 1 - max over channels of the specular
 * layer's albedo estimate mix(f0, 1, s(rough, mu, z)) (ggx_gen_schlick_ior_s,
 * z = sqrt|(eta - 1) / (eta + 1)|), times Cycles' multi-bounce darkening with
 * Multiscatter GGX. */
struct PrincipledLayer {
  vec3 spec_factor; /* on F(h) * single-scattering GGX: 1 + Fms (1 - E) / E, or 1 */
  vec3 spec_albedo; /* the layer's albedo estimate, what the base loses */
  float base_weight;
};

FL_FN PrincipledLayer principled_layer(float alpha, float mu, float eta, vec3 f0, bool multi) {
  PrincipledLayer l;
  l.spec_factor = vec3(1.0f);
  l.spec_albedo = vec3(0.0f);
  l.base_weight = 1.0f;
  if (eta == 1.0f) return l; /* Cycles adds no specular closure */
  float rough = sqrt(alpha);
  float z = sqrt(abs((eta - 1.0f) / (eta + 1.0f)));
  float s = fl_table_read_3d(rough, mu, z, FL_TABLE_GGX_GEN_SCHLICK_IOR_S, FL_GGX_S_SIZE);
  vec3 darkening = vec3(1.0f);
  if (multi) {
    float f0_real = fl_f0_from_ior(eta);
    vec3 fss = mix(f0, vec3(1.0f), fl_unit_lerp_of(f0_real, 1.0f, fl_fresnel_dielectric_fss(eta)));
    l.spec_factor = ggx_multiscatter_factor(rough, mu, fss);
    darkening = l.spec_factor / (1.0f + ggx_missing_energy(rough, mu));
  }
  l.spec_albedo = darkening * mix(f0, vec3(1.0f), s);
  float top = max(max(l.spec_albedo.x, l.spec_albedo.y), l.spec_albedo.z);
  l.base_weight = clamp(1.0f - top, 0.0f, 1.0f);
  return l;
}

/* The metal layer's factor on F82(h) * single-scattering GGX (1 without Multiscatter). */
FL_FN vec3 principled_metal_factor(float alpha, float mu, vec3 f0, vec3 b, bool multi) {
  if (!multi) return vec3(1.0f);
  return ggx_multiscatter_factor(sqrt(alpha), mu, fl_f82_fss(f0, b));
}

FL_NAMESPACE_END

#endif /* FASTLERP_PRINCIPLED_H */
