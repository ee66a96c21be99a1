/* Scene buffers shared by the CPU and Vulkan backends: layouts and bindings.
 *
 * Every struct follows GLSL std430 rules (a vec3 is 16-byte aligned and the
 * scalar after it packs into its fourth word); the C++ side checks sizes and
 * offsets with static_assert below. Triangle data is stored in BVH order, so
 * a leaf's triangles are contiguous and need no index indirection.
 *
 * Buffer access goes through FL_FETCH(buffer, index): in C++ it reads the
 * KernelGlobals pointer of that name, in GLSL the storage buffer of that
 * name (the KernelGlobals pattern of Cycles' kernels).
 *
 * A shader that defines FL_RENDER_SHADER before including this file gets
 * the blocks of the path tracer (render.comp) declared, one that defines
 * FL_PARITY_SHADER those of the parity shader (parity.comp), one that
 * defines FL_LIGHT_PARITY_SHADER the scene's buffers at the path tracer's
 * bindings and those of the light parity shader (light_parity.comp).
 */
#ifndef FASTLERP_LAYOUT_H
#define FASTLERP_LAYOUT_H

#include "common.h"

/* Descriptor bindings of set 0 (GLSL). */
#define FL_BINDING_NODES 0
#define FL_BINDING_TRI_VERTS 1
#define FL_BINDING_TRI_NORMALS 2
#define FL_BINDING_TRI_MATERIAL 3
#define FL_BINDING_MATERIALS 4
#define FL_BINDING_LIGHTS 5
#define FL_BINDING_LIGHT_CDF 6
#define FL_BINDING_FRAME 7
#define FL_BINDING_ACCUM 8
#define FL_BINDING_COUNTERS 9
#define FL_BINDING_LIGHT_TREE 10
#define FL_BINDING_TRI_LIGHT 11
#define FL_BINDING_TRI_UVS 12
#define FL_BINDING_TEXTURE_REFS 13
#define FL_BINDING_TEXTURE_IMAGES 14
#define FL_BINDING_TEXELS 15
#define FL_BINDING_CONVERGED 16 /* uint per window pixel: adaptive sampling stopped it */
#define FL_BINDING_MEASURED 17  /* float pool of measured BRDFs (measured.h) */
#define FL_RENDER_BINDING_COUNT 18

/* render.comp: a workgroup renders one FL_RENDER_TILE^2 tile of the pixel
 * window for one accumulation slot (RenderPush). */
#define FL_RENDER_TILE 8
#define FL_RENDER_WORKGROUP_SIZE 64

/* Light types: one header each under light/, one switch in lights.h. */
#define FL_LIGHT_POINT 0u    /* sphere of radius >= 0; spot when cos_half_spot > -1 */
#define FL_LIGHT_SUN 1u      /* distant disk of angular radius >= 0 */
#define FL_LIGHT_AREA 2u     /* one-sided rectangle or ellipse */
#define FL_LIGHT_TRIANGLE 3u /* emissive triangle, index into the triangle buffers */
#define FL_LIGHT_WORLD 4u    /* constant background */
#define FL_LIGHT_ENV 5u      /* equirectangular environment map (light/env.h) */

/* Light flags: seen by camera rays (Blender's visible_camera, off by
 * default); a point light drawn as Cycles' soft-falloff disk facing the
 * shaded point instead of a sphere (use_soft_falloff, on by default); an
 * area light that is an ellipse rather than a rectangle. */
#define FL_LIGHT_FLAG_CAMERA 1u
#define FL_LIGHT_FLAG_SOFT_DISK 2u
#define FL_LIGHT_FLAG_ELLIPSE 4u

/* FrameParams.light_sampler: how bounded lights are picked (lights.h). */
#define FL_LIGHT_SAMPLER_TREE 0u
#define FL_LIGHT_SAMPLER_POWER 1u

/* LightTreeNode.flags. */
#define FL_LIGHT_TREE_LEAF 1u
#define FL_LIGHT_TREE_TWO_SIDED 2u
#define FL_LIGHT_TREE_ANALYTIC 4u /* holds a point or area light (light_intersect) */

/* Tri material word: low 24 bits material index, this bit = smooth normals,
 * FL_TRI_UV_BIT = the triangle has texture coordinates (TriUVs). */
#define FL_TRI_SMOOTH_BIT 0x80000000u
#define FL_TRI_UV_BIT 0x40000000u
#define FL_TRI_MATERIAL_MASK 0x00ffffffu

/* The light index of a triangle that is not a light (tri_light). */
#define FL_NO_LIGHT 0xffffffffu

/* Integrator modes. */
#define FL_MODE_PAPER 0u
#define FL_MODE_NEE 1u

#define FL_CAMERA_PERSPECTIVE 0u
#define FL_CAMERA_ORTHOGRAPHIC 1u

#define FL_BVH_STACK_SIZE 64

/* parity.comp (Vulkan tests): the shared sampling functions over arrays, one
 * item per invocation, with the keys of the CPU API (sampling_module.cpp). */
#define FL_PARITY_WORKGROUP_SIZE 64
#define FL_PARITY_BINDING_INPUTS 0  /* ParityInput[]: set 0 of parity.comp */
#define FL_PARITY_BINDING_RECORDS 1 /* ParityRecord[] */
#define FL_PARITY_BINDING_COUNT 2
/* ParityPush.op: what item i computes; every op also fills words and uniforms. */
#define FL_PARITY_OP_UNIFORMS 0u /* rng only, key (i, block, seed) */
#define FL_PARITY_OP_SAMPLE 1u   /* lobe_sample with the uniforms of block 0 */
#define FL_PARITY_OP_PDF 2u      /* lobe_pdf(wo, inputs[i].dir, param) */
#define FL_PARITY_OP_EVAL 3u     /* bsdf_ggx_eval(wo, inputs[i].dir, param) */
#define FL_PARITY_OP_SAMPLER 4u  /* uniforms: sampler_group of (pixel, sample i, group block) */

/* light_parity.comp (Vulkan tests): light_api.h's light_record over arrays of
 * LightQuery, with the scene's buffers at the path tracer's bindings and
 * these two after them; FL_BINDING_ACCUM, _COUNTERS and _CONVERGED are not
 * read (bound to the queries). */
#define FL_LIGHT_PARITY_BINDING_QUERIES 18 /* LightQuery[] */
#define FL_LIGHT_PARITY_BINDING_RECORDS 19 /* LightRecord[] */
#define FL_LIGHT_PARITY_BINDING_COUNT 20

/* Every shared struct is one field list, X(S, type, name) per field: the
 * C++ and GLSL structs are declared from it (FL_DECLARE_STRUCT), and the C++
 * side derives from the same list the std430 check and the descriptor that
 * the Python packing builds its numpy dtypes from (_core.layouts(),
 * layout_info.h). Adding a field is one line here. Field types: float, uint,
 * vec2, vec3, vec4, uvec4. */
#define FL_DECLARE_FIELD(S, T, name) T name;
#define FL_DECLARE_STRUCT(S, FIELDS) \
  struct S {                         \
    FIELDS(FL_DECLARE_FIELD, S)      \
  };

FL_NAMESPACE_BEGIN

/* Two-wide BVH node: two child slots, each a box and (index, count).
 * count > 0: a leaf of triangles [index, index + count); count = 0 and
 * index > 0: the interior node `index`; count = 0 and index = 0: an empty
 * slot (node 0 is the root, never a child). */
#define FL_BVH_NODE_FIELDS(X, S) \
  X(S, vec3, a_lo)               \
  X(S, uint, a_index)            \
  X(S, vec3, a_hi)               \
  X(S, uint, a_count)            \
  X(S, vec3, b_lo)               \
  X(S, uint, b_index)            \
  X(S, vec3, b_hi)               \
  X(S, uint, b_count)
FL_DECLARE_STRUCT(BvhNode, FL_BVH_NODE_FIELDS)

/* The three corners of a triangle (w unused). */
#define FL_TRI_VERTS_FIELDS(X, S) X(S, vec4, v0) X(S, vec4, v1) X(S, vec4, v2)
FL_DECLARE_STRUCT(TriVerts, FL_TRI_VERTS_FIELDS)

/* Per-corner shading normals (w unused); only read for smooth triangles. */
#define FL_TRI_NORMALS_FIELDS(X, S) X(S, vec4, n0) X(S, vec4, n1) X(S, vec4, n2)
FL_DECLARE_STRUCT(TriNormals, FL_TRI_NORMALS_FIELDS)

/* Per-corner texture coordinates (uv0, uv1 in uv01; uv2 in uv2.xy). */
#define FL_TRI_UVS_FIELDS(X, S) X(S, vec4, uv01) X(S, vec4, uv2)
FL_DECLARE_STRUCT(TriUVs, FL_TRI_UVS_FIELDS)

/* A material of kind `type` (materials.h: the registry and its switch).
 * param is s (LERP) or the roughness (GGX). emission is emitted radiance in
 * W/(m^2 sr), added on both sides. Each *_tex is FL_NO_TEXTURE (the constant
 * is used) or the TextureRef whose value replaces it at a shading point;
 * normal_tex is a tangent-space normal map (Blender's Normal Map node) of
 * strength normal_strength, or FL_NO_TEXTURE. A MIX or ADD material combines
 * the materials child_a and child_b (materials.h). A MEASURED material's BRDF
 * is the block at word `table` of the measured pool (measured.h). DIELECTRIC and
 * METAL (the Principled BSDF's layers) read tint (f0 = F0 * specular tint, or the
 * F82 tint), ior (eta), flags (FL_MATERIAL_FLAG_*) and smoothness (the Fast Lerp s
 * of the specular lobe); GGX reads flags. emission_tex (FL_NO_TEXTURE: none) is an
 * image whose colour multiplies emission at a point (a textured Emission Color). */
#define FL_MATERIAL_FIELDS(X, S) \
  X(S, vec3, color)              \
  X(S, uint, type)               \
  X(S, vec3, emission)           \
  X(S, float, param)             \
  X(S, uint, color_tex)          \
  X(S, uint, param_tex)          \
  X(S, uint, normal_tex)         \
  X(S, float, normal_strength)   \
  X(S, uint, child_a)            \
  X(S, uint, child_b)            \
  X(S, uint, table)              \
  X(S, uint, reserved1)          \
  X(S, vec3, tint)               \
  X(S, float, ior)               \
  X(S, uint, flags)              \
  X(S, float, smoothness)        \
  X(S, uint, emission_tex)       \
  X(S, uint, reserved3)
FL_DECLARE_STRUCT(Material, FL_MATERIAL_FIELDS)

/* An image texture input (textures.h): the Mapping node's first two rows
 * (uv' = (dot(map_u, (u, v, 0, 1)), dot(map_v, ...))), the image, the
 * channel read (0-3 one of r, g, b, a; FL_CHANNEL_COLOR the colour, or its
 * luminance for a scalar input) and FL_TEXTURE_* flags. */
#define FL_TEXTURE_REF_FIELDS(X, S) \
  X(S, vec4, map_u)                 \
  X(S, vec4, map_v)                 \
  X(S, uint, image)                 \
  X(S, uint, channel)               \
  X(S, uint, flags)                 \
  X(S, uint, reserved)
FL_DECLARE_STRUCT(TextureRef, FL_TEXTURE_REF_FIELDS)

/* One image of the texel pool: width x height texels from word `offset` of
 * the texel buffer, row 0 at v = 0; format FL_TEXEL_* (one word per RGBA8
 * texel, four per RGBA32F texel). */
#define FL_TEXTURE_IMAGE_FIELDS(X, S) \
  X(S, uint, offset) X(S, uint, width) X(S, uint, height) X(S, uint, format)
FL_DECLARE_STRUCT(TextureImage, FL_TEXTURE_IMAGE_FIELDS)

/* A light in world space; the fields used depend on type. `radiance` is
 * radiance in W/(m^2 sr) of the emitting surface, except for the two delta
 * lights, where it is what a delta light has instead:
 *   POINT    p = centre, radius; radiance of the sphere or disk surface, or
 *            for radius 0 the intensity in W/sr; a spot when
 *            cos_half_spot > -1: axis = spot direction, cos_half_spot,
 *            spot_smooth = (1 - cos_half_spot) * blend;
 *   SUN      axis = direction toward the sun, cos_radius = cos(angular
 *            radius); radiance of the disk, or for angle 0 the irradiance
 *            in W/m^2 of a surface facing it;
 *   AREA     p = centre, u, v = half-extent axes, axis = emitting normal,
 *            area, FL_LIGHT_FLAG_ELLIPSE; radiance;
 *   TRIANGLE index = triangle (BVH order); radiance from its material;
 *   WORLD    radiance of the background;
 *   ENV      index = the image (texture_images), radiance = strength, p.xy =
 *            (cos, sin) of the Z rotation, u.xy = the size of its sampling
 *            table, which starts the texel buffer (light/env.h).
 * tree_trail: the light's path in the light tree (light/tree.h); flags:
 * FL_LIGHT_FLAG_*. */
#define FL_LIGHT_FIELDS(X, S) \
  X(S, vec3, p)               \
  X(S, uint, type)            \
  X(S, vec3, u)               \
  X(S, uint, tree_trail)      \
  X(S, vec3, v)               \
  X(S, float, area)           \
  X(S, vec3, axis)            \
  X(S, float, radius)         \
  X(S, vec3, radiance)        \
  X(S, uint, index)           \
  X(S, float, cos_half_spot)  \
  X(S, float, spot_smooth)    \
  X(S, float, cos_radius)     \
  X(S, uint, flags)
FL_DECLARE_STRUCT(Light, FL_LIGHT_FIELDS)

/* Everything per frame: camera, film, settings. cam_x, cam_y, cam_z are the
 * world-space camera axes (cam_z points backward: the camera looks down -z);
 * the rendered pixel window is [x0, x1) x [y0, y1), row 0 at the top;
 * light_total is the sum of light selection weights (the CDF's last value);
 * lights [0, analytic_light_count) are analytic, the rest triangles, and
 * lights [0, infinite_light_count) are suns and the world; light_tree_nodes
 * 0: no light tree; light_sampler: FL_LIGHT_SAMPLER_*; the render draws
 * samples [first_sample, first_sample + samples) of a frame of total_samples
 * (a farm splits one frame's samples into ranges) with sampler_kind
 * (FL_SAMPLER_*, sampler.h) and sobol_index_mask(total_samples), set by
 * scene_frame; depth of field as
 * Cycles' thin lens: aperture_size (lens radius, m; 0 = a pinhole),
 * focal_distance along the view axis, aperture_blades (0 = a disk),
 * aperture_rotation (rad) and inv_aperture_ratio (1 / Blender's ratio); light paths as Cycles'
 * panel: a vertex after more than max_bounces scatters in all, max_diffuse_bounces diffuse or
 * max_glossy_bounces glossy ones only gathers emission, and a contribution whose r + g + b exceeds
 * 3 * clamp is scaled down to it (0: off), clamp_direct for light reaching the first vertex and the
 * camera, clamp_indirect for the rest. */
#define FL_FRAME_FIELDS(X, S)      \
  X(S, vec3, cam_origin)           \
  X(S, uint, cam_type)             \
  X(S, vec3, cam_x)                \
  X(S, float, cam_left)            \
  X(S, vec3, cam_y)                \
  X(S, float, cam_right)           \
  X(S, vec3, cam_z)                \
  X(S, float, cam_bottom)          \
  X(S, float, cam_top)             \
  X(S, float, clip_start)          \
  X(S, float, clip_end)            \
  X(S, uint, width)                \
  X(S, uint, height)               \
  X(S, uint, x0)                   \
  X(S, uint, y0)                   \
  X(S, uint, x1)                   \
  X(S, uint, y1)                   \
  X(S, uint, max_bounces)          \
  X(S, uint, mode)                 \
  X(S, uint, light_count)          \
  X(S, float, light_total)         \
  X(S, uint, seed_lo)              \
  X(S, uint, seed_hi)              \
  X(S, uint, analytic_light_count) \
  X(S, uint, infinite_light_count) \
  X(S, uint, light_tree_nodes)     \
  X(S, uint, light_sampler)        \
  X(S, uint, reserved_light)       \
  X(S, uint, first_sample)         \
  X(S, uint, total_samples)        \
  X(S, uint, sampler_kind)         \
  X(S, uint, sobol_index_mask)     \
  X(S, float, aperture_size)       \
  X(S, float, focal_distance)      \
  X(S, float, aperture_blades)     \
  X(S, float, aperture_rotation)   \
  X(S, float, inv_aperture_ratio)  \
  X(S, uint, max_diffuse_bounces)  \
  X(S, uint, max_glossy_bounces)   \
  X(S, float, clamp_direct)        \
  X(S, float, clamp_indirect)      \
  X(S, uint, frame_reserved0)      \
  X(S, uint, frame_reserved1)      \
  X(S, uint, frame_reserved2)
FL_DECLARE_STRUCT(FrameParams, FL_FRAME_FIELDS)

/* A node of the light tree (light/tree.h), and the bounds of one light or a
 * set of lights (Conty Estevez and Kulla 2018, section 4.1; pbrt-v4's
 * LightBounds): a box, the power phi, a cone of emitting normals (axis,
 * cos_theta_o), the spread of emission about each normal (cos_theta_e);
 * FL_LIGHT_TREE_TWO_SIDED emitters emit about -axis too. child = the second
 * child of an interior node (the first is the next node), the light of a
 * leaf; flags: FL_LIGHT_TREE_*. */
#define FL_LIGHT_TREE_NODE_FIELDS(X, S) \
  X(S, vec3, lo)                        \
  X(S, float, phi)                      \
  X(S, vec3, hi)                        \
  X(S, float, cos_theta_o)              \
  X(S, vec3, axis)                      \
  X(S, float, cos_theta_e)              \
  X(S, uint, child)                     \
  X(S, uint, flags)                     \
  X(S, uint, reserved0)                 \
  X(S, uint, reserved1)
FL_DECLARE_STRUCT(LightTreeNode, FL_LIGHT_TREE_NODE_FIELDS)

/* One accumulator of render.comp: the sums over the samples of one pixel
 * that fall in one slot (sample s goes to slot s % RenderPush.slots), as
 * render.cpp accumulates them: sum = radiance rgb and alpha, sum_sq of the
 * squared radiance; depth is the nearest, valid once count > 0; sum_class_a
 * the radiance of the samples of adaptive sampling's half (integrator.h);
 * shift = the slot's first radiance K, sum_dev and sum_sq_dev the sums of
 * L - K and (L - K)^2, which do not cancel in float32 for a bright pixel of
 * little noise as sum_sq - sum^2 / n does (Chan, Golub and LeVeque 1983;
 * render.py takes the better conditioned of the two per channel). */
#define FL_PIXEL_ACCUM_FIELDS(X, S) \
  X(S, vec4, sum)                   \
  X(S, vec3, sum_sq)                \
  X(S, uint, count)                 \
  X(S, vec3, albedo)                \
  X(S, float, depth)                \
  X(S, vec3, normal)                \
  X(S, uint, reserved)              \
  X(S, vec3, sum_class_a)           \
  X(S, uint, reserved_a)            \
  X(S, vec3, shift)                 \
  X(S, uint, reserved_s)            \
  X(S, vec3, sum_dev)               \
  X(S, uint, reserved_d)            \
  X(S, vec3, sum_sq_dev)            \
  X(S, uint, reserved_q)
FL_DECLARE_STRUCT(PixelAccum, FL_PIXEL_ACCUM_FIELDS)

/* Totals of a render on the device: rays traced (a 64-bit count in two
 * words) and the invocations whose loops the driver cut short (render.comp). */
#define FL_RENDER_COUNTERS_FIELDS(X, S) \
  X(S, uint, rays_lo) X(S, uint, rays_hi) X(S, uint, cut_short) X(S, uint, reserved)
FL_DECLARE_STRUCT(RenderCounters, FL_RENDER_COUNTERS_FIELDS)

/* Push constants of one render.comp dispatch: samples [sample_begin,
 * sample_end) of the tile rows [tile_row_begin, tile_row_begin + groups y)
 * of the window, over `slots` accumulators per pixel (workgroups z);
 * probe_iterations is the trip count of the loop that detects a cut. */
#define FL_RENDER_PUSH_FIELDS(X, S) \
  X(S, uint, sample_begin)          \
  X(S, uint, sample_end)            \
  X(S, uint, slots)                 \
  X(S, uint, tile_row_begin)        \
  X(S, uint, probe_iterations)      \
  X(S, uint, reserved0)             \
  X(S, uint, reserved1)             \
  X(S, uint, reserved2)
FL_DECLARE_STRUCT(RenderPush, FL_RENDER_PUSH_FIELDS)

/* Push constants of one parity dispatch: items first <= i < end; wo.xyz is
 * the unit wo of the call; lobe is FL_LOBE_LERP or FL_LOBE_GGX
 * (sampling_api.h); param is s (Fast Lerp) or alpha (GGX); for op SAMPLER:
 * the pixel index, FL_SAMPLER_* and sobol_index_mask of the sample total. */
#define FL_PARITY_PUSH_FIELDS(X, S) \
  X(S, vec4, wo)                    \
  X(S, uint, op)                    \
  X(S, uint, lobe)                  \
  X(S, uint, first)                 \
  X(S, uint, end)                   \
  X(S, uint, block)                 \
  X(S, uint, seed_lo)               \
  X(S, uint, seed_hi)               \
  X(S, float, param)                \
  X(S, uint, pixel)                 \
  X(S, uint, sampler_kind)          \
  X(S, uint, index_mask)            \
  X(S, uint, reserved)
FL_DECLARE_STRUCT(ParityPush, FL_PARITY_PUSH_FIELDS)

/* Input of parity item i (ops PDF and EVAL): the direction wi in xyz. */
#define FL_PARITY_INPUT_FIELDS(X, S) X(S, vec4, dir)
FL_DECLARE_STRUCT(ParityInput, FL_PARITY_INPUT_FIELDS)

/* Output of parity item i: words = rng_pcg4d(i, block, seed_lo, seed_hi),
 * uniforms = rng_uniform4 of the same key; SAMPLE: the BsdfSample (wi in
 * wi_pdf.xyz, pdf in w, weight, flags); PDF, EVAL: the function's value. */
#define FL_PARITY_RECORD_FIELDS(X, S) \
  X(S, uvec4, words)                  \
  X(S, vec4, uniforms)                \
  X(S, vec4, wi_pdf)                  \
  X(S, float, weight)                 \
  X(S, float, value)                  \
  X(S, uint, flags)                   \
  X(S, uint, reserved)
FL_DECLARE_STRUCT(ParityRecord, FL_PARITY_RECORD_FIELDS)

/* Push constants of one light_parity.comp dispatch: queries first <= i < end
 * answered by light_record(op, ...) (FL_LIGHT_OP_*, light_api.h). */
#define FL_LIGHT_PARITY_PUSH_FIELDS(X, S) \
  X(S, uint, op) X(S, uint, first) X(S, uint, end) X(S, uint, reserved)
FL_DECLARE_STRUCT(LightParityPush, FL_LIGHT_PARITY_PUSH_FIELDS)

/* One question to the light functions (light_api.h): the shading point or
 * ray origin x with shading normal n, `light` the light asked about (ops on
 * one light), v the uniforms (sampling ops) or the unit ray direction (hit
 * ops), tmax the ray's end, bsdf_pdf the density that drew the ray and
 * flags FL_LIGHT_QUERY_* (light_intersect's use_mis and camera_ray). */
#define FL_LIGHT_QUERY_FIELDS(X, S) \
  X(S, vec3, x)                     \
  X(S, uint, light)                 \
  X(S, vec3, n)                     \
  X(S, float, tmax)                 \
  X(S, vec3, v)                     \
  X(S, float, bsdf_pdf)             \
  X(S, uint, flags)                 \
  X(S, uint, reserved0)             \
  X(S, uint, reserved1)             \
  X(S, uint, reserved2)
FL_DECLARE_STRUCT(LightQuery, FL_LIGHT_QUERY_FIELDS)

/* The answer of light_record: a LightSample (wi, dist, radiance, pdf, valid,
 * delta), a LightHit (dist = t, pdf, radiance) or a radiance, with the pick
 * (index, pmf and light_pick_pmf of index); which fields an op fills:
 * light_api.h. */
#define FL_LIGHT_RECORD_FIELDS(X, S) \
  X(S, vec3, wi)                     \
  X(S, float, dist)                  \
  X(S, vec3, radiance)               \
  X(S, float, pdf)                   \
  X(S, uint, valid)                  \
  X(S, uint, delta)                  \
  X(S, uint, index)                  \
  X(S, float, pmf)                   \
  X(S, float, pmf_of_index)          \
  X(S, uint, reserved0)              \
  X(S, uint, reserved1)              \
  X(S, uint, reserved2)
FL_DECLARE_STRUCT(LightRecord, FL_LIGHT_RECORD_FIELDS)

/* Every shared struct, for the C++ checks and the Python descriptor. */
#define FL_SHARED_STRUCTS(X)                      \
  X(BvhNode, FL_BVH_NODE_FIELDS)                  \
  X(TriVerts, FL_TRI_VERTS_FIELDS)                \
  X(TriNormals, FL_TRI_NORMALS_FIELDS)            \
  X(TriUVs, FL_TRI_UVS_FIELDS)                    \
  X(Material, FL_MATERIAL_FIELDS)                 \
  X(TextureRef, FL_TEXTURE_REF_FIELDS)            \
  X(TextureImage, FL_TEXTURE_IMAGE_FIELDS)        \
  X(Light, FL_LIGHT_FIELDS)                       \
  X(FrameParams, FL_FRAME_FIELDS)                 \
  X(LightTreeNode, FL_LIGHT_TREE_NODE_FIELDS)     \
  X(PixelAccum, FL_PIXEL_ACCUM_FIELDS)            \
  X(RenderCounters, FL_RENDER_COUNTERS_FIELDS)    \
  X(RenderPush, FL_RENDER_PUSH_FIELDS)            \
  X(ParityPush, FL_PARITY_PUSH_FIELDS)            \
  X(ParityInput, FL_PARITY_INPUT_FIELDS)          \
  X(ParityRecord, FL_PARITY_RECORD_FIELDS)        \
  X(LightParityPush, FL_LIGHT_PARITY_PUSH_FIELDS) \
  X(LightQuery, FL_LIGHT_QUERY_FIELDS)            \
  X(LightRecord, FL_LIGHT_RECORD_FIELDS)

FL_NAMESPACE_END

#ifdef __cplusplus
#include "layout_info.h"
namespace fastlerp {
static_assert(FL_RENDER_WORKGROUP_SIZE == FL_RENDER_TILE * FL_RENDER_TILE,
              "a render workgroup is one tile");

/* The scene as the shared kernel code sees it on the CPU. */
struct KernelGlobals {
  const BvhNode *nodes;
  const TriVerts *tri_verts;
  const TriNormals *tri_normals;
  const uint *tri_material;
  const Material *materials;
  const Light *lights;
  const float *light_cdf;
  FrameParams frame;
  const LightTreeNode *light_tree;
  const uint *tri_light; /* per triangle: its light, or FL_NO_LIGHT */
  const TriUVs *tri_uvs;
  const TextureRef *texture_refs;
  const TextureImage *texture_images;
  const uint *texels;
  const float *measured; /* measured.h's pool */
};
}  // namespace fastlerp
#define FL_KG_DECL const KernelGlobals &kg,
#define FL_KG kg,
#define FL_FETCH(buffer, i) kg.buffer[i]
#define FL_FRAME kg.frame
#else
#define FL_KG_DECL
#define FL_KG
#define FL_FETCH(buffer, i) buffer[i]
#define FL_FRAME frame
#endif

#if !defined(__cplusplus) && (defined(FL_RENDER_SHADER) || defined(FL_LIGHT_PARITY_SHADER))
layout(std430, set = 0, binding = FL_BINDING_NODES) restrict readonly buffer Nodes {
  BvhNode nodes[];
};
layout(std430, set = 0, binding = FL_BINDING_TRI_VERTS) restrict readonly buffer TriVertsBuf {
  TriVerts tri_verts[];
};
layout(std430, set = 0, binding = FL_BINDING_TRI_NORMALS) restrict readonly buffer TriNormalsBuf {
  TriNormals tri_normals[];
};
layout(std430, set = 0, binding = FL_BINDING_TRI_MATERIAL) restrict readonly buffer TriMaterials {
  uint tri_material[];
};
layout(std430, set = 0, binding = FL_BINDING_MATERIALS) restrict readonly buffer Materials {
  Material materials[];
};
layout(std430, set = 0, binding = FL_BINDING_LIGHTS) restrict readonly buffer Lights {
  Light lights[];
};
layout(std430, set = 0, binding = FL_BINDING_LIGHT_CDF) restrict readonly buffer LightCdf {
  float light_cdf[];
};
layout(std430, set = 0, binding = FL_BINDING_LIGHT_TREE) restrict readonly buffer LightTree {
  LightTreeNode light_tree[];
};
layout(std430, set = 0, binding = FL_BINDING_TRI_LIGHT) restrict readonly buffer TriLights {
  uint tri_light[];
};
layout(std430, set = 0, binding = FL_BINDING_TRI_UVS) restrict readonly buffer TriUVsBuf {
  TriUVs tri_uvs[];
};
layout(std430, set = 0, binding = FL_BINDING_TEXTURE_REFS) restrict readonly buffer TextureRefs {
  TextureRef texture_refs[];
};
layout(std430, set = 0,
       binding = FL_BINDING_TEXTURE_IMAGES) restrict readonly buffer TextureImages {
  TextureImage texture_images[];
};
layout(std430, set = 0, binding = FL_BINDING_TEXELS) restrict readonly buffer Texels {
  uint texels[];
};
layout(std430, set = 0, binding = FL_BINDING_FRAME) restrict readonly buffer Frame {
  FrameParams frame;
};
layout(std430, set = 0, binding = FL_BINDING_MEASURED) restrict readonly buffer Measured {
  float measured[];
};
#endif

#if !defined(__cplusplus) && defined(FL_RENDER_SHADER)
layout(push_constant, std430) uniform RenderPushBlock { RenderPush push; };
layout(std430, set = 0, binding = FL_BINDING_ACCUM) restrict buffer Accum { PixelAccum accum[]; };
layout(std430, set = 0, binding = FL_BINDING_COUNTERS) restrict buffer Counters {
  RenderCounters counters;
};
layout(std430, set = 0, binding = FL_BINDING_CONVERGED) restrict readonly buffer Converged {
  uint converged[];
};
#endif

#if !defined(__cplusplus) && defined(FL_LIGHT_PARITY_SHADER)
layout(push_constant, std430) uniform LightParityPushBlock { LightParityPush push; };
layout(std430, set = 0, binding = FL_LIGHT_PARITY_BINDING_QUERIES) readonly buffer Queries {
  LightQuery queries[];
};
layout(std430, set = 0, binding = FL_LIGHT_PARITY_BINDING_RECORDS) writeonly buffer Records {
  LightRecord records[];
};
#endif

#if !defined(__cplusplus) && defined(FL_PARITY_SHADER)
layout(push_constant, std430) uniform ParityPushBlock { ParityPush push; };
layout(std430, set = 0, binding = FL_PARITY_BINDING_INPUTS) readonly buffer ParityInputs {
  ParityInput inputs[];
};
layout(std430, set = 0, binding = FL_PARITY_BINDING_RECORDS) writeonly buffer ParityRecords {
  ParityRecord records[];
};
#endif

#endif /* FASTLERP_LAYOUT_H */
