/* The path tracer shared by both backends: one camera sample of one pixel.
 *
 * Two light-transport modes:
 *   PAPER  BSDF sampling only; light counts where a path hits an emitter (the
 *          paper's path tracer). Delta lights are invisible to it.
 *   NEE    next-event estimation of one light per vertex, combined with the
 *          BSDF-sampled hits by the power heuristic. At the first vertex a
 *          lobe may draw extra BSDF samples of direct light
 *          (material_direct_probes): its n_b BSDF samples then each count
 *          1 / n_b of the light they find and weigh n_b p against the light
 *          sample's density (Veach 1997, section 9.2.2, with sample counts).
 *          The extra samples gather only sources that light sampling also
 *          draws there; the path's own BSDF ray collects the others (the
 *          constant world, a light of pick probability 0) with weight 1
 *          (lights.h, BsdfRayMis), so each source's weights still sum to one,
 *          and an extra sample that meets no such source traces no ray.
 * On a Fast Lerp surface NEE needs f cos = colour * p(wi), which has no closed
 * form. It uses an unbiased stratified estimate of p (bsdf_lerp_pdf_n with a
 * random jitter), and both MIS weights use one deterministic proxy density
 * q = bsdf_lerp_pdf_n(..., FL_LERP_PROXY_NODES, 1/2). Any deterministic q
 * keeps the weights summing to one, so the estimator stays unbiased.
 *
 * Random numbers: the named dimensions of sampler.h, keyed by (pixel, global
 * sample index, seed), so a pixel's samples do not depend on threads, tiles
 * or the render border.
 */
#ifndef FASTLERP_INTEGRATOR_H
#define FASTLERP_INTEGRATOR_H

#include "bsdf.h"
#include "common.h"
#include "intersect.h"
#include "layout.h"
#include "lights.h"
#include "materials.h"
#include "rng.h"
#include "sampler.h"
#include "shading.h"

#define FL_RR_START_BOUNCE 3u

FL_NAMESPACE_BEGIN

struct PathSample {
  vec3 radiance;
  float alpha; /* 1 where the camera ray hit a surface or a light */
  vec3 albedo; /* colour of the first surface */
  float depth; /* distance along the camera's -z to the first hit, or FL_FLT_MAX */
  vec3 normal; /* shading normal of the first surface, facing the camera */
  uint rays;
};

struct CameraRay {
  vec3 org;
  vec3 dir;
  float tmin;
  float tmax;
};

/* A point of Cycles' aperture for uniforms u in [0, 1)^2, on the unit disk
 * or the regular polygon of `blades` corners inscribed in it, rotated, x
 * squeezed by the anamorphic ratio (camera_sample_aperture: a concentric
 * disk mapping, regular_polygon_sample). Area measure: uniform. */
FL_FN vec2 camera_sample_aperture(FL_KG_DECL float u1, float u2) {
  float blades = FL_FRAME.aperture_blades;
  vec2 b;
  if (blades < 3.0f) {
    /* Shirley-Chiu concentric square-to-disk */
    float a = 2.0f * u1 - 1.0f;
    float c = 2.0f * u2 - 1.0f;
    float r = 0.0f;
    float phi = 0.0f;
    if (a * a > c * c) {
      r = a;
      phi = (FL_PI * 0.25f) * (c / a);
    } else if (c != 0.0f) {
      r = c;
      phi = FL_HALF_PI - (FL_PI * 0.25f) * (a / c);
    }
    b = vec2(r * cos(phi), r * sin(phi));
  } else {
    float corner = floor(u1 * blades);
    float u = sqrt(u1 * blades - corner);
    float v = u2 * u;
    u = 1.0f - u;
    float angle = FL_PI / blades;
    float qx = (u + v) * cos(angle);
    float qy = (u - v) * sin(angle);
    float rot = FL_FRAME.aperture_rotation + corner * FL_TWO_PI / blades;
    float cr = cos(rot);
    float sr = sin(rot);
    b = vec2(cr * qx - sr * qy, sr * qx + cr * qy);
  }
  return vec2(b.x * FL_FRAME.inv_aperture_ratio, b.y);
}

/* Camera ray through (px + u1, py + u2): a box pixel filter of one pixel,
 * row 0 at the top of the image; with an aperture, Cycles' thin lens: the
 * ray leaves lens point (ul1, ul2) of the aperture toward the point where
 * the pinhole ray meets the plane of focus (focal_distance along the view
 * axis). Clip distances stay along the view axis, as Cycles'. */
FL_FN CameraRay camera_ray(FL_KG_DECL uint px, uint py, float u1, float u2, float ul1, float ul2) {
  float sx = (float(px) + u1) / float(FL_FRAME.width);
  float sy = 1.0f - (float(py) + u2) / float(FL_FRAME.height);
  float xs = mix(FL_FRAME.cam_left, FL_FRAME.cam_right, sx);
  float ys = mix(FL_FRAME.cam_bottom, FL_FRAME.cam_top, sy);
  bool ortho = FL_FRAME.cam_type == FL_CAMERA_ORTHOGRAPHIC;
  CameraRay cr;
  if (!(FL_FRAME.aperture_size > 0.0f)) { /* a pinhole */
    cr.org = ortho ? FL_FRAME.cam_origin + FL_FRAME.cam_x * xs + FL_FRAME.cam_y * ys
                   : FL_FRAME.cam_origin;
    cr.dir = ortho ? -FL_FRAME.cam_z
                   : normalize(FL_FRAME.cam_x * xs + FL_FRAME.cam_y * ys - FL_FRAME.cam_z);
  } else {
    /* camera coordinates: x right, y up, looking down -z */
    vec3 p = ortho ? vec3(xs, ys, 0.0f) : vec3(0.0f);
    vec3 d = ortho ? vec3(0.0f, 0.0f, -1.0f) : vec3(xs, ys, -1.0f);
    vec2 lens = camera_sample_aperture(FL_KG ul1, ul2) * FL_FRAME.aperture_size;
    vec3 focus = p + d * FL_FRAME.focal_distance; /* d.z = -1 */
    p = p + vec3(lens.x, lens.y, 0.0f);
    d = focus - p;
    cr.org = FL_FRAME.cam_origin + FL_FRAME.cam_x * p.x + FL_FRAME.cam_y * p.y;
    cr.dir = normalize(FL_FRAME.cam_x * d.x + FL_FRAME.cam_y * d.y + FL_FRAME.cam_z * d.z);
  }
  cr.tmin = FL_FRAME.clip_start; /* along the ray, as Cycles */
  cr.tmax = FL_FRAME.clip_end;
  return cr;
}

/* Offset of a spawned ray's origin off the surface along the geometric normal. */
FL_FN vec3 fl_offset_origin(vec3 p, vec3 ng) {
  float m = max(max(abs(p.x), abs(p.y)), abs(p.z));
  return p + ng * (1e-5f * max(m, 1e-2f));
}

/* Shading normal tilted toward ng just enough that the mirror reflection of
 * wo leaves the true surface at least as steeply as t = min(0.9 wo.ng, 0.01),
 * the rule of Cycles' ensure_valid_specular_reflection. In the plane of ng
 * and the tangential part x of n, with n' = cos(b) ng + sin(b) x, the
 * reflection's height is Ix sin(2b) + Iz cos(2b) = A cos(2b - delta), so
 * 2b = delta + acos(t / A), the root between ng (b = 0) and n. */
FL_FN vec3 fl_valid_specular_normal(vec3 ng, vec3 wo, vec3 n) {
  float iz = dot(wo, ng);
  float t = min(0.9f * iz, 0.01f);
  float nw = dot(n, wo);
  if (2.0f * nw * dot(n, ng) - iz >= t) return n;
  vec3 xt = n - ng * dot(n, ng);
  float len = length(xt);
  if (!(len > 0.0f)) return ng;
  vec3 x = xt / len;
  float ix = dot(wo, x);
  float amp = sqrt(ix * ix + iz * iz);
  float two_b = atan(ix, iz) + acos(clamp(t / amp, -1.0f, 1.0f));
  float b = clamp(0.5f * two_b, 0.0f, atan(len, dot(n, ng)));
  return normalize(ng * cos(b) + x * sin(b));
}

/* Cycles' film_clamp_light: a contribution whose |r| + |g| + |b| exceeds
 * 3 * clamp is scaled down to that sum; clamp 0 leaves it. `direct` is light
 * reaching the camera or the first vertex (Cycles' bounce 0). */
FL_FN vec3 fl_clamp_light(FL_KG_DECL vec3 c, bool direct) {
  float clamp = direct ? FL_FRAME.clamp_direct : FL_FRAME.clamp_indirect;
  float sum = abs(c.x) + abs(c.y) + abs(c.z);
  return (clamp > 0.0f && sum > 3.0f * clamp) ? c * (3.0f * clamp / sum) : c;
}

/* Light that the extra BSDF sample k (uniforms u) of the first vertex finds
 * (integrator.h's file comment): only what light sampling also draws (the
 * bounded lights, the light-sampled emissive triangles, an environment map,
 * sun disks), weighted by the power heuristic at density n_b p against light
 * sampling from xo (shading normal n, local frame t, bt, n) with share 1 / n_b;
 * the path's own BSDF ray collects the rest (bsdf_ray_mis). Cheap where it
 * finds nothing: without light-sampled triangles it first meets the analytic
 * lights (the light tree) and the sampled background along its direction and
 * traces no ray if there are none, an any-hit ray if there is one; the lerp
 * density is evaluated only for a found light. The sample's weight and
 * colour included, the throughput not; `rays` says whether it traced one. */
struct ProbeLight {
  vec3 light;
  uint rays;
};

FL_FN ProbeLight direct_probe(FL_KG_DECL ShadingPoint sp, vec3 wo_l, vec3 u, vec3 xo, vec3 n,
                              vec3 t, vec3 bt, float n_b) {
  MaterialParams m = sp.mat;
  ProbeLight pl;
  pl.light = vec3(0.0f);
  pl.rays = 0u;
  MaterialSample bs = material_sample(FL_KG m, wo_l, u);
  if (bs.flags == FL_SAMPLE_ABSORBED || !(max(max(bs.weight.x, bs.weight.y), bs.weight.z) > 0.0f))
    return pl;
  vec3 wi = normalize(t * bs.wi.x + bt * bs.wi.y + n * bs.wi.z);
  if (dot(wi, sp.ng) <= 0.0f) return pl;
  BsdfRayMis mis = bsdf_ray_mis(0.0f, 1.0f / n_b, 0.0f, true);
  bool triangles = FL_FRAME.light_count > FL_FRAME.analytic_light_count;
  bool background = light_background_sampled(FL_KG wi);
  LightsAlong ahead = lights_along(FL_KG xo, wi, n, FL_FLT_MAX, mis, false, true);
  float tmax = FL_FLT_MAX;
  bool any_hit = false;
  if (!triangles) {
    uint sources = ahead.count + (background ? 1u : 0u);
    if (sources == 0u) return pl;
    any_hit = sources == 1u; /* is the one source visible */
    if (!background) tmax = ahead.t_far;
  }
  Hit hit = scene_intersect(FL_KG xo, wi, 0.0f, tmax, any_hit);
  pl.rays = 1u;
  bool escaped = hit.prim == FL_NO_HIT;
  bool emitter = !escaped && !any_hit && FL_FETCH(tri_light, hit.prim) != FL_NO_LIGHT;
  bool lit = escaped ? ahead.count > 0u
                     : !any_hit && ahead.count > 0u &&
                           lights_along(FL_KG xo, wi, n, hit.t, mis, false, true).count > 0u;
  if (!(lit || emitter || (escaped && background))) return pl;
  mis.pdf = n_b * material_mis_pdf(FL_KG m, wo_l, bs.wi);
  vec3 found =
      lit ? light_intersect(FL_KG xo, wi, n, escaped ? FL_FLT_MAX : hit.t, mis, false) : vec3(0.0f);
  if (escaped && background) found = found + light_background(FL_KG xo, wi, n, mis, false);
  if (emitter) {
    MaterialParams mh = shading_point(FL_KG hit, wi, 0.5f).mat;
    found = found +
            mh.emission * bsdf_ray_weight(mis, light_emitter_pdf(FL_KG hit.prim, xo, n, wi, hit.t));
  }
  pl.light = found * bs.weight * bump_shadowing(sp, n, wi, m.kind == FL_MATERIAL_DIFFUSE, false);
  return pl;
}

/* Cycles' sample_is_class_A: the half of a pixel's samples that adaptive
 * sampling compares with all of them, by the parity of the sample index's odd
 * bits (Christensen et al. 2018, "Progressive multi-jittered sample
 * sequences", section 10.2.1), which keeps a stratified pair in one half. */
FL_FN bool sample_is_class_a(uint sample_index) {
  uint v = sample_index & 0xaaaaaaaau;
  v ^= v >> 16u;
  v ^= v >> 8u;
  v ^= v >> 4u;
  v ^= v >> 2u;
  v ^= v >> 1u;
  return (v & 1u) != 0u;
}

/* One camera sample of pixel (px, py): radiance and the first-hit passes. */
FL_FN PathSample path_trace(FL_KG_DECL uint px, uint py, uint sample_index) {
  uint pixel = py * FL_FRAME.width + px;
  PathSample ps;
  ps.radiance = vec3(0.0f);
  ps.alpha = 0.0f;
  ps.albedo = vec3(0.0f);
  ps.depth = FL_FLT_MAX;
  ps.normal = vec3(0.0f);
  ps.rays = 0u;

  Sampler smp = sampler_make(FL_FRAME.sampler_kind, pixel, sample_index, FL_FRAME.seed_lo,
                             FL_FRAME.seed_hi, FL_FRAME.sobol_index_mask);
  CameraDims u_cam = sampler_camera(smp);
  CameraRay cr = camera_ray(FL_KG px, py, u_cam.film.x, u_cam.film.y, u_cam.lens.x, u_cam.lens.y);
  vec3 org = cr.org;
  vec3 dir = cr.dir;
  float tmin = cr.tmin;
  float tmax = cr.tmax;
  vec3 throughput = vec3(1.0f);
  bool use_mis = false; /* false after the camera and after delta bounces */
  float bsdf_pdf = 0.0f;
  vec3 prev_n = vec3(0.0f, 0.0f, 1.0f);
  bool nee = FL_FRAME.mode == FL_MODE_NEE;
  float direct_share = 1.0f; /* of light-sampled sources this ray finds: 1 / n_b of its vertex */
  uint diffuse_bounces = 0u; /* scatters of each kind so far */
  uint glossy_bounces = 0u;

  for (uint bounce = 0u;; bounce++) {
    Hit hit = scene_intersect(FL_KG org, dir, tmin, tmax, false);
    ps.rays++;
    /* What this ray finds was scattered at vertex bounce - 1 (Cycles' clamp bounce). */
    bool direct = bounce <= 1u;
    BsdfRayMis mis = bsdf_ray_mis(bsdf_pdf, direct_share, 1.0f, use_mis && nee);
    ps.radiance =
        ps.radiance + fl_clamp_light(FL_KG throughput * light_intersect(FL_KG org, dir, prev_n,
                                                                        hit.t, mis, bounce == 0u),
                                     direct);
    if (hit.prim == FL_NO_HIT) {
      ps.radiance =
          ps.radiance + fl_clamp_light(FL_KG throughput * light_background(FL_KG org, dir, prev_n,
                                                                           mis, bounce == 0u),
                                       direct);
      break;
    }

    /* The BSDF group's roulette uniform picks a Mix / Add Shader's leaf and
     * comes back remapped (u_rest) for Russian roulette. */
    BsdfDims ub = sampler_bsdf(smp, bounce);
    ShadingPoint sp = shading_point(FL_KG hit, dir, ub.roulette);
    MaterialParams m = sp.mat;
    vec3 wo = sp.wo;
    vec3 ng = sp.ng;

    if (bounce == 0u) {
      ps.alpha = 1.0f;
      ps.albedo = m.color;
      ps.normal = sp.ns;
      ps.depth = hit.t * dot(dir, -FL_FRAME.cam_z);
    }

    /* Emission, weighted against the light sampling of this triangle. */
    if (fl_luminance(m.emission) > 0.0f) {
      float w = mis.use_mis ? bsdf_ray_weight(
                                  mis, light_emitter_pdf(FL_KG hit.prim, org, prev_n, dir, hit.t))
                            : 1.0f;
      ps.radiance = ps.radiance + fl_clamp_light(FL_KG throughput * m.emission * w, direct);
    }
    /* A vertex within every limit still gathers direct light (NEE and the
     * emission its BSDF ray finds), as Cycles: max_bounces = 0 is direct
     * lighting only, diffuse_bounces = 0 no light bounced off a diffuse one. */
    if (!material_reflects(m) || bounce > FL_FRAME.max_bounces ||
        diffuse_bounces > FL_FRAME.max_diffuse_bounces ||
        glossy_bounces > FL_FRAME.max_glossy_bounces)
      break;

    /* Shading frame; fall back to the geometric normal where the shading
     * normal faces away from the viewer, and keep specular reflections above
     * the true surface as Cycles does. */
    vec3 n = dot(sp.ns, wo) > 1e-6f ? sp.ns : ng;
    /* Cycles lifts specular lobes' normals (maybe_ensure_valid_specular_reflection);
     * a normal-mapped diffuse lobe keeps its normal and takes bump_shadowing. */
    if (material_is_specular(m)) n = fl_valid_specular_normal(ng, wo, n);
    bool diffuse = m.kind == FL_MATERIAL_DIFFUSE;
    vec3 t = fl_tangent(n);
    vec3 bt = fl_bitangent(n);
    vec3 wo_l = vec3(dot(wo, t), dot(wo, bt), dot(wo, n));
    vec3 xo = fl_offset_origin(sp.p, ng);
    /* BSDF samples of this vertex's direct light: the path's own and the probes. */
    uint probes =
        (nee && bounce == 0u && FL_FRAME.light_total > 0.0f) ? material_direct_probes(m) : 0u;
    float n_b = float(probes + 1u);

    if (nee && FL_FRAME.light_count > 0u && !material_is_delta(m)) {
      LightDims ul = sampler_light(smp, bounce);
      LightSample ls = light_sample(FL_KG xo, n, vec3(ul.pick, ul.position.x, ul.position.y));
      if (ls.valid && dot(ls.wi, ng) > 0.0f) {
        vec3 wi_l = vec3(dot(ls.wi, t), dot(ls.wi, bt), dot(ls.wi, n));
        /* bump shadowing: its sign test on every lobe, its G1 on the diffuse ones */
        vec3 f_diffuse = material_eval_diffuse(m, wo_l, wi_l);
        vec3 f = (material_eval(FL_KG m, wo_l, wi_l, ul.lerp_jitter) - f_diffuse) *
                     bump_shadowing(sp, n, ls.wi, false, true) +
                 f_diffuse * bump_shadowing(sp, n, ls.wi, true, true);
        if (max(max(f.x, f.y), f.z) > 0.0f) {
          float dist = ls.dist < FL_FLT_MAX ? ls.dist * 0.9999f : FL_FLT_MAX;
          Hit shadow = scene_intersect(FL_KG xo, ls.wi, 0.0f, dist, true);
          ps.rays++;
          if (shadow.prim == FL_NO_HIT) {
            float w =
                ls.delta ? 1.0f : fl_mis_power(ls.pdf, n_b * material_mis_pdf(FL_KG m, wo_l, wi_l));
            ps.radiance =
                ps.radiance +
                fl_clamp_light(FL_KG throughput * f * ls.radiance * (w / ls.pdf), bounce == 0u);
          }
        }
      }
    }

    for (uint k = 0u; k < probes; k++) {
      ProbeLight pl = direct_probe(FL_KG sp, wo_l, sampler_probe(smp, k).bsdf, xo, n, t, bt, n_b);
      ps.rays += pl.rays;
      ps.radiance = ps.radiance + fl_clamp_light(FL_KG throughput * pl.light, true);
    }

    MaterialSample bs = material_sample(FL_KG m, wo_l, ub.bsdf);
    if (bs.flags == FL_SAMPLE_ABSORBED || !(max(max(bs.weight.x, bs.weight.y), bs.weight.z) > 0.0f))
      break;
    vec3 wi = normalize(t * bs.wi.x + bt * bs.wi.y + n * bs.wi.z);
    if (dot(wi, ng) <= 0.0f) break; /* below the true surface: absorbed */
    bool diffuse_lobe = diffuse || (m.kind == FL_MATERIAL_DIELECTRIC &&
                                    (bs.flags & FL_SAMPLE_GLOSSY) == 0u); /* its base */
    throughput = throughput * bs.weight * bump_shadowing(sp, n, wi, diffuse_lobe, false);
    /* Cycles' glossy label is the lobe that drew the direction; Fast Lerp at s = 0 is diffuse. */
    if ((bs.flags & FL_SAMPLE_GLOSSY) != 0u)
      glossy_bounces++;
    else
      diffuse_bounces++;
    use_mis = (bs.flags & FL_SAMPLE_DELTA) == 0u;
    /* Only MIS reads it: the paper's mode never pays for the lerp density. */
    bsdf_pdf = (use_mis && nee) ? n_b * material_mis_pdf(FL_KG m, wo_l, bs.wi) : 0.0f;
    direct_share = 1.0f / n_b;
    prev_n = n;

    if (bounce >= FL_RR_START_BOUNCE) {
      /* survival sqrt(max throughput), as Cycles: fewer rare, heavy paths */
      float q = min(0.95f, sqrt(max(max(throughput.x, throughput.y), throughput.z)));
      if (!(m.u_rest < q)) break;
      throughput = throughput / q;
    }
    org = xo;
    dir = wi;
    tmin = 0.0f;
    tmax = FL_FLT_MAX;
  }
  return ps;
}

/* Largest radiance one sample adds to a film channel: sums of squares over
 * FL_SAMPLER_MAX_SAMPLES (2^21) samples stay finite floats (render.cpp asserts it). */
#define FL_MAX_SAMPLE_RADIANCE 1e16f

/* What a finite sample radiance adds to the film: clamped to
 * +-FL_MAX_SAMPLE_RADIANCE (the backends drop NaN and infinite samples first). */
FL_FN float film_channel(float x) {
  return min(max(x, -FL_MAX_SAMPLE_RADIANCE), FL_MAX_SAMPLE_RADIANCE);
}
FL_FN vec3 film_radiance(vec3 L) {
  return vec3(film_channel(L.x), film_channel(L.y), film_channel(L.z));
}

FL_NAMESPACE_END

#endif /* FASTLERP_INTEGRATOR_H */
