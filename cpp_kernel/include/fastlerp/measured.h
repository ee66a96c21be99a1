/* Measured BRDFs: a MERL table (Matusik et al. 2003) and its importance sampling.
 *
 * One BRDF is a block of FL_MEASURED_FLOATS floats at word `base` of the
 * measured pool (binding FL_BINDING_MEASURED; several BRDFs follow each other):
 *   [0, 3 CELLS)   f in 1/sr, red, green, blue tables over MERL's cells
 *                  (theta_half i, theta_diff j, phi_diff k; k fastest), the
 *                  channel scales applied, negative = not measured
 *                  (fastlerp_kernel/merl.py describes the format);
 *   then FL_MEASURED_THETA_O_BINS sampling tables, one per incidence bin.
 * Lookup (measured_f): trilinear in MERL's continuous indices
 *   i = sqrt(theta_h / (pi/2)) 90,  j = theta_d / (pi/2) 90,  k = phi_d / pi 180,
 * cell (i, j, k) holding f at the integer indices; phi_d wraps with period
 * pi (reciprocity), i and j clamp at their last cell; only measured corners
 * count, their weights renormalised (merl.py's "linear", its reference).
 *
 * Sampling (Lawrence et al. 2004's per-incidence tables, over the half
 * vector as pbrt-v4's MeasuredBxDF): for the incidence bin b of theta_o
 * (centres b / (N - 1) 89 degrees: normal incidence is a centre, and the
 * last still sees light above the horizon), a piecewise-constant density of the
 * half vector h in wo's azimuthal frame over cells bounded by MERL's own
 * theta_h edges e_k = (k / 90)^2 (pi/2) (fine near the specular peak, which
 * stays at h = n for every wo) and FL_MEASURED_PHI_H_BINS azimuth bins over
 * [0, pi], mirrored to [-pi, 0] with probability 1/2 (an isotropic BRDF is
 * symmetric about wo's plane). Within a cell h is uniform in solid angle, so
 *   p_b(h) = P_b(k) P_b(m | k) / (2 Omega_km),
 *   Omega_km = (cos e_k - cos e_{k+1}) pi / FL_MEASURED_PHI_H_BINS,
 * and wi = reflect(wo, h) has p(wi) = p(h) / (4 wo.h). The cell masses are
 * f_avg cos(theta_i) 4 (wo.h) at 2 x 2 points per cell times Omega (built by
 * src/measured_module.cpp with this file's measured_f), each CDF mixed with
 * FL_MEASURED_FLOOR of a uniform one, so no cell where f > 0 has p = 0. wo
 * between two bin centres picks either with linear weights; the pdf is the
 * same mixture, in closed form: two table reads per bin.
 * Table layout of bin b (FL_MEASURED_BIN floats): the marginal CDF over k
 * (90 floats, P(k) = cdf[k] - cdf[k - 1]), then 90 conditional CDFs over m.
 *
 * The BSDF contract of bsdf.h holds with f_avg = (f_r + f_g + f_b) / 3 as the
 * achromatic f; measured_color gives the chromaticity f / f_avg.
 */
#ifndef FASTLERP_MEASURED_H
#define FASTLERP_MEASURED_H

#include "bsdf.h"
#include "common.h"
#include "layout.h"

#define FL_MEASURED_THETA_H 90u
#define FL_MEASURED_THETA_D 90u
#define FL_MEASURED_PHI_D 180u
#define FL_MEASURED_CELLS 1458000u /* 90 * 90 * 180 */
#define FL_MEASURED_THETA_O_BINS 32u
#define FL_MEASURED_PHI_H_BINS 64u
#define FL_MEASURED_BIN 5850u               /* 90 * (1 + FL_MEASURED_PHI_H_BINS) */
#define FL_MEASURED_SAMPLING 4374000u       /* 3 * FL_MEASURED_CELLS: where the bins start */
#define FL_MEASURED_FLOATS 4561200u         /* + FL_MEASURED_THETA_O_BINS * FL_MEASURED_BIN */
#define FL_MEASURED_FLOOR 1e-3f             /* share of each CDF spread uniformly */
#define FL_MEASURED_THETA_O_LAST 1.5533430f /* 89 degrees: the last bin's centre */

FL_NAMESPACE_BEGIN

/* Weighted sums of the measured (non-negative) values of the cells a lookup reads. */
struct MeasuredSum {
  vec3 acc;
  vec3 wsum;
};

/* s plus cell `cell`'s three channels with weight w, each where measured. */
FL_FN MeasuredSum measured_add(FL_KG_DECL MeasuredSum s, uint cell, float w) {
  float r = FL_FETCH(measured, cell);
  float g = FL_FETCH(measured, cell + FL_MEASURED_CELLS);
  float b = FL_FETCH(measured, cell + 2u * FL_MEASURED_CELLS);
  vec3 v = vec3(r >= 0.0f ? w : 0.0f, g >= 0.0f ? w : 0.0f, b >= 0.0f ? w : 0.0f);
  s.acc = s.acc + v * vec3(max(r, 0.0f), max(g, 0.0f), max(b, 0.0f));
  s.wsum = s.wsum + v;
  return s;
}

/* f (RGB, 1/sr) of the BRDF at `base` for wo, wi on the +z side; 0 below. */
FL_FN vec3 measured_f(FL_KG_DECL uint base, vec3 wo, vec3 wi) {
  if (wo.z <= 0.0f || wi.z <= 0.0f) return vec3(0.0f);
  vec3 h = normalize(wo + wi);
  float st = sqrt(h.x * h.x + h.y * h.y);
  float cp = st > 0.0f ? h.x / st : 1.0f;
  float sp = st > 0.0f ? h.y / st : 0.0f;
  /* d = Ry(-theta_h) Rz(-phi_h) wi in the frame (t, b, h) */
  vec3 t = vec3(h.z * cp, h.z * sp, -st);
  vec3 b = vec3(-sp, cp, 0.0f);
  float dx = dot(wi, t);
  float dy = dot(wi, b);
  float theta_h = atan(st, h.z);
  float theta_d = atan(sqrt(dx * dx + dy * dy), dot(wi, h));
  float phi_d = atan(dy, dx);
  if (phi_d < 0.0f) phi_d = phi_d + FL_PI;
  float ci = sqrt(theta_h / FL_HALF_PI) * float(FL_MEASURED_THETA_H);
  float cj = theta_d / FL_HALF_PI * float(FL_MEASURED_THETA_D);
  float ck = phi_d / FL_PI * float(FL_MEASURED_PHI_D);
  uint i0 = min(uint(ci), FL_MEASURED_THETA_H - 1u);
  uint j0 = min(uint(cj), FL_MEASURED_THETA_D - 1u);
  float kf = floor(ck);
  uint k0 = uint(kf) % FL_MEASURED_PHI_D;
  float fi = clamp(ci - float(i0), 0.0f, 1.0f);
  float fj = clamp(cj - float(j0), 0.0f, 1.0f);
  float fk = clamp(ck - kf, 0.0f, 1.0f);
  /* the 8 corners written out: llvmpipe limits the loop iterations of an
   * invocation group (render.comp), so the lookup runs no loop */
  uint i1 = min(i0 + 1u, FL_MEASURED_THETA_H - 1u);
  uint j1 = min(j0 + 1u, FL_MEASURED_THETA_D - 1u);
  uint k1 = (k0 + 1u) % FL_MEASURED_PHI_D;
  uint r00 = base + (i0 * FL_MEASURED_THETA_D + j0) * FL_MEASURED_PHI_D;
  uint r01 = base + (i0 * FL_MEASURED_THETA_D + j1) * FL_MEASURED_PHI_D;
  uint r10 = base + (i1 * FL_MEASURED_THETA_D + j0) * FL_MEASURED_PHI_D;
  uint r11 = base + (i1 * FL_MEASURED_THETA_D + j1) * FL_MEASURED_PHI_D;
  float gi = 1.0f - fi;
  float gj = 1.0f - fj;
  float gk = 1.0f - fk;
  MeasuredSum a;
  a.acc = vec3(0.0f);
  a.wsum = vec3(0.0f);
  a = measured_add(FL_KG a, r00 + k0, gi * gj * gk);
  a = measured_add(FL_KG a, r00 + k1, gi * gj * fk);
  a = measured_add(FL_KG a, r01 + k0, gi * fj * gk);
  a = measured_add(FL_KG a, r01 + k1, gi * fj * fk);
  a = measured_add(FL_KG a, r10 + k0, fi * gj * gk);
  a = measured_add(FL_KG a, r10 + k1, fi * gj * fk);
  a = measured_add(FL_KG a, r11 + k0, fi * fj * gk);
  a = measured_add(FL_KG a, r11 + k1, fi * fj * fk);
  vec3 acc = a.acc;
  vec3 wsum = a.wsum;
  return vec3(wsum.x > 0.0f ? acc.x / wsum.x : 0.0f, wsum.y > 0.0f ? acc.y / wsum.y : 0.0f,
              wsum.z > 0.0f ? acc.z / wsum.z : 0.0f);
}

/* 1 - cos(e_k) of MERL's theta_h edge e_k = (k / 90)^2 pi/2, without cancellation. */
FL_FN float measured_edge_omc(uint k) {
  float x = float(k) / float(FL_MEASURED_THETA_H);
  float s = sin(0.25f * FL_PI * x * x);
  return 2.0f * s * s;
}

/* The two incidence bins around theta_o = atan(st, z) and the second's weight. */
struct MeasuredBins {
  uint b0;
  float w1;
};

FL_FN MeasuredBins measured_bins(float st, float z) {
  float x = atan(st, z) / FL_MEASURED_THETA_O_LAST * float(FL_MEASURED_THETA_O_BINS - 1u);
  x = clamp(x, 0.0f, float(FL_MEASURED_THETA_O_BINS - 1u));
  MeasuredBins mb;
  mb.b0 = min(uint(x), FL_MEASURED_THETA_O_BINS - 2u);
  mb.w1 = clamp(x - float(mb.b0), 0.0f, 1.0f);
  return mb;
}

/* Probability of entry i of the CDF of n floats at word `at`. */
FL_FN float measured_pmf(FL_KG_DECL uint at, uint i) {
  float lo = i > 0u ? FL_FETCH(measured, at + i - 1u) : 0.0f;
  return FL_FETCH(measured, at + i) - lo;
}

/* lo + step where the CDF of n floats at `at` has cdf[lo + step - 1] <= u. */
FL_FN uint measured_step(FL_KG_DECL uint at, uint n, float u, uint lo, uint step) {
  return lo + step <= n - 1u && FL_FETCH(measured, at + lo + step - 1u) <= u ? lo + step : lo;
}

/* The first entry i of the CDF of n <= 128 floats at `at` with u < cdf[i] (the
 * last one if none): a search of fixed steps, no loop (see measured_f). */
FL_FN uint measured_find(FL_KG_DECL uint at, uint n, float u) {
  uint lo = measured_step(FL_KG at, n, u, 0u, 64u);
  lo = measured_step(FL_KG at, n, u, lo, 32u);
  lo = measured_step(FL_KG at, n, u, lo, 16u);
  lo = measured_step(FL_KG at, n, u, lo, 8u);
  lo = measured_step(FL_KG at, n, u, lo, 4u);
  lo = measured_step(FL_KG at, n, u, lo, 2u);
  return measured_step(FL_KG at, n, u, lo, 1u);
}

/* Density of bin b's tables at cell (k, m), per steradian of h (both mirrors). */
FL_FN float measured_bin_pdf_h(FL_KG_DECL uint base, uint b, uint k, uint m) {
  uint at = base + FL_MEASURED_SAMPLING + b * FL_MEASURED_BIN;
  float p = measured_pmf(FL_KG at, k) *
            measured_pmf(FL_KG at + FL_MEASURED_THETA_H + k * FL_MEASURED_PHI_H_BINS, m);
  float omega = (measured_edge_omc(k + 1u) - measured_edge_omc(k)) * FL_TWO_PI /
                float(FL_MEASURED_PHI_H_BINS);
  return p / omega;
}

/* Density per steradian of measured_sample at wi (wo's side; 0 elsewhere). */
FL_FN float measured_pdf(FL_KG_DECL uint base, vec3 wo, vec3 wi) {
  bool flip = wo.z < 0.0f;
  vec3 o = fl_flip_z(wo, flip);
  vec3 i = fl_flip_z(wi, flip);
  if (i.z <= 0.0f || o.z <= 0.0f) return 0.0f;
  vec3 h = normalize(o + i);
  float oh = dot(o, h);
  if (!(oh > 0.0f)) return 0.0f;
  float so = sqrt(o.x * o.x + o.y * o.y);
  float cx = so > 0.0f ? o.x / so : 1.0f;
  float sy = so > 0.0f ? o.y / so : 0.0f;
  float hx = h.x * cx + h.y * sy;
  float hy = h.y * cx - h.x * sy;
  float phi = atan(abs(hy), hx);
  uint m = min(uint(phi / FL_PI * float(FL_MEASURED_PHI_H_BINS)), FL_MEASURED_PHI_H_BINS - 1u);
  float theta_h = atan(sqrt(hx * hx + hy * hy), h.z);
  uint k =
      min(uint(sqrt(theta_h / FL_HALF_PI) * float(FL_MEASURED_THETA_H)), FL_MEASURED_THETA_H - 1u);
  MeasuredBins mb = measured_bins(so, o.z);
  float p = (1.0f - mb.w1) * measured_bin_pdf_h(FL_KG base, mb.b0, k, m) +
            mb.w1 * measured_bin_pdf_h(FL_KG base, mb.b0 + 1u, k, m);
  return p / (4.0f * oh);
}

/* f_avg * cos(theta_i): the achromatic eval of bsdf.h's contract. */
FL_FN float measured_eval(FL_KG_DECL uint base, vec3 wo, vec3 wi) {
  bool flip = wo.z < 0.0f;
  vec3 o = fl_flip_z(wo, flip);
  vec3 i = fl_flip_z(wi, flip);
  vec3 f = measured_f(FL_KG base, o, i);
  return (f.x + f.y + f.z) * (1.0f / 3.0f) * max(i.z, 0.0f);
}

/* f / f_avg at (wo, wi): what multiplies the achromatic eval and weight (1 where f = 0). */
FL_FN vec3 measured_color(FL_KG_DECL uint base, vec3 wo, vec3 wi) {
  bool flip = wo.z < 0.0f;
  vec3 f = measured_f(FL_KG base, fl_flip_z(wo, flip), fl_flip_z(wi, flip));
  float avg = (f.x + f.y + f.z) * (1.0f / 3.0f);
  return avg > 0.0f ? f / avg : vec3(1.0f);
}

/* One sample of the tables; u.x picks theta_h, u.y the azimuth, u.z the
 * incidence bin and then the mirror side. */
FL_FN BsdfSample measured_sample(FL_KG_DECL uint base, vec3 wo, vec3 u) {
  bool flip = wo.z < 0.0f;
  vec3 o = fl_flip_z(wo, flip);
  BsdfSample bs;
  bs.wi = vec3(0.0f, 0.0f, 1.0f);
  bs.pdf = 0.0f;
  bs.weight = 0.0f;
  bs.flags = FL_SAMPLE_ABSORBED;
  if (o.z <= 0.0f) return bs;
  float so = sqrt(o.x * o.x + o.y * o.y);
  float cx = so > 0.0f ? o.x / so : 1.0f;
  float sy = so > 0.0f ? o.y / so : 0.0f;
  MeasuredBins mb = measured_bins(so, o.z);
  uint b = mb.b0;
  float uz = u.z;
  if (uz < mb.w1) {
    b = b + 1u;
    uz = uz / mb.w1;
  } else {
    uz = (uz - mb.w1) / (1.0f - mb.w1);
  }
  uint at = base + FL_MEASURED_SAMPLING + b * FL_MEASURED_BIN;
  uint k = measured_find(FL_KG at, FL_MEASURED_THETA_H, u.x);
  float pk = measured_pmf(FL_KG at, k);
  float rk = pk > 0.0f ? clamp((u.x - (FL_FETCH(measured, at + k) - pk)) / pk, 0.0f, 1.0f) : 0.5f;
  uint row = at + FL_MEASURED_THETA_H + k * FL_MEASURED_PHI_H_BINS;
  uint m = measured_find(FL_KG row, FL_MEASURED_PHI_H_BINS, u.y);
  float pm = measured_pmf(FL_KG row, m);
  float rm = pm > 0.0f ? clamp((u.y - (FL_FETCH(measured, row + m) - pm)) / pm, 0.0f, 1.0f) : 0.5f;
  float omc = mix(measured_edge_omc(k), measured_edge_omc(k + 1u), rk);
  float cos_h = 1.0f - omc;
  float sin_h = sqrt(max(0.0f, omc * (2.0f - omc)));
  float phi = (float(m) + rm) * FL_PI / float(FL_MEASURED_PHI_H_BINS);
  if (uz < 0.5f) phi = -phi;
  float hx = sin_h * cos(phi);
  float hy = sin_h * sin(phi);
  vec3 h = vec3(hx * cx - hy * sy, hx * sy + hy * cx, cos_h);
  float oh = dot(o, h);
  vec3 i = 2.0f * oh * h - o;
  bs.wi = fl_flip_z(i, flip);
  if (!(oh > 0.0f) || i.z <= 0.0f) return bs;
  bs.pdf = measured_pdf(FL_KG base, o, i);
  float fcos = measured_eval(FL_KG base, o, i);
  if (!(bs.pdf > 0.0f)) return bs;
  bs.weight = fcos / bs.pdf;
  bs.flags = FL_SAMPLE_REFLECT;
  return bs;
}

FL_NAMESPACE_END

#endif /* FASTLERP_MEASURED_H */
