/* The sampler: every uniform of a camera sample, by named dimension.
 *
 * A path asks for the dimensions of a 4D group (camera, or BSDF or light at
 * one bounce) and gets four uniforms in [0, 1 - 2^-24], each k * 2^-24 for
 * an integer k, as pure functions of (pixel, sample index, group, seed), so
 * that a sample does not depend on threads, tiles, the render border or the
 * machine that draws it. Two samplers:
 *
 *   SOBOL   (default) Owen-scrambled Sobol after Burley, "Practical
 *           Hash-based Owen Scrambling", JCGT 9(4), 2020, with Joe and Kuo's
 *           direction numbers. The primary groups (the camera and the first
 *           two vertices' BSDF and light groups) are dimensions 0-19 of one
 *           pattern, so that the pixel position, the first two bounces'
 *           lobes and their light samples are stratified jointly; the
 *           first vertex's extra BSDF samples (probes) are its lobe's
 *           uniforms with leading bits flipped (sampler_probe_flip); every
 *           later group is its own 4D pattern of dimensions
 *           0-3. Each pattern shuffles the sample index with its own nested
 *           uniform scramble (Burley section 4, padding by shuffling) and
 *           Owen-scrambles each of its dimensions, seeded by a hash of
 *           (pixel, pattern, dimension, seed). Samples of one pixel are
 *           therefore stratified and not independent; pixels and patterns
 *           are.
 *   RANDOM  independent uniforms: rng.h's pcg4d of (pixel, sample index *
 *           FL_SAMPLER_GROUPS_PER_SAMPLE + group, seed).
 *
 * The shuffled Sobol index is masked to the next power of two at or above
 * the render's total sample count (FrameParams.sobol_index_mask): the
 * scramble maps [0, 2^m) onto itself, so the first 2^m samples stay a full
 * net, and the direction loop runs m rather than 32 times. The sample index
 * a path is given is its global index in the frame, so a render split into
 * sample ranges draws the same samples as one render.
 */
#ifndef FASTLERP_SAMPLER_H
#define FASTLERP_SAMPLER_H

#include "common.h"
#include "rng.h"

#define FL_SAMPLER_SOBOL 0u
#define FL_SAMPLER_RANDOM 1u

/* The layout of a sample's dimensions: group 0 is the camera, then two groups
 * per path vertex (bounce b = 0 .. max_bounces). */
#define FL_SAMPLER_GROUP_CAMERA 0u /* x, y: pixel filter; z, w: lens (depth of field) */
#define FL_SAMPLER_GROUP_BSDF 1u   /* + 2 b. x, y, z: BSDF sample; w: Russian roulette */
#define FL_SAMPLER_GROUP_LIGHT                          \
  2u /* + 2 b. x, y: point on the light; z: light pick; \
        w: jitter of the lerp density estimate */
#define FL_SAMPLER_GROUPS_PER_BOUNCE 2u
/* + k: the first vertex's extra BSDF sample k < FL_SAMPLER_MAX_PROBES of direct
 * light (integrator.h). x, y, z: BSDF sample; Sobol derives it from group 1. */
#define FL_SAMPLER_GROUP_PROBE 2044u
#define FL_SAMPLER_MAX_PROBES 4u
/* Groups a sample may use: the random sampler's key packs (sample index,
 * group) into one 32-bit word, which bounds the bounces and the samples. */
#define FL_SAMPLER_GROUPS_PER_SAMPLE 2048u
#define FL_SAMPLER_MAX_BOUNCES 1000u /* 1 + 2 (1000 + 1) <= 2048 groups */
#define FL_SAMPLER_MAX_SAMPLES (0xffffffffu / FL_SAMPLER_GROUPS_PER_SAMPLE + 1u) /* 2^21 */

/* The Sobol table: dimensions 0 .. FL_SOBOL_DIMS - 1, index bits 0 .. FL_SOBOL_BITS - 1
 * (the shuffled index stays below FL_SAMPLER_MAX_SAMPLES = 2^21). */
#define FL_SOBOL_DIMS 20u
#define FL_SOBOL_BITS 21u
#define FL_SOBOL_COLUMNS 399 /* (FL_SOBOL_DIMS - 1) * FL_SOBOL_BITS */
/* The primary groups are groups 0 .. FL_SAMPLER_PRIMARY_GROUPS - 1: the camera and the BSDF
 * and light groups of bounces 0 and 1. */
#define FL_SAMPLER_PRIMARY_GROUPS 5u

FL_NAMESPACE_BEGIN

/* Sobol generator matrices of dimensions 1-19 (dimension 0 is the identity),
 * Joe and Kuo's new-joe-kuo-6.21201 (scipy.stats.qmc.Sobol's): column k of
 * dimension d (the image of index bit k) at (d - 1) * FL_SOBOL_BITS + k,
 * bit-reversed so that bit 0 is the value's most significant. A constant
 * array rather than a storage buffer: 1596 bytes, no binding, and one source
 * for both languages. */
#ifdef __cplusplus
#define FL_TABLE const
#else
#define FL_TABLE /* a private global: a const array indexed at run time is copied per call */
#endif
FL_TABLE uint fl_sobol_columns[FL_SOBOL_COLUMNS] = {
    0x00000001u, 0x00000003u, 0x00000005u, 0x0000000fu, 0x00000011u, 0x00000033u, 0x00000055u,
    0x000000ffu, 0x00000101u, 0x00000303u, 0x00000505u, 0x00000f0fu, 0x00001111u, 0x00003333u,
    0x00005555u, 0x0000ffffu, 0x00010001u, 0x00030003u, 0x00050005u, 0x000f000fu, 0x00110011u,
    0x00000001u, 0x00000003u, 0x00000006u, 0x00000009u, 0x00000017u, 0x0000003au, 0x00000071u,
    0x000000a3u, 0x00000116u, 0x00000339u, 0x00000677u, 0x000009aau, 0x00001601u, 0x00003903u,
    0x00007706u, 0x0000aa09u, 0x00010117u, 0x0003033au, 0x00060671u, 0x000909a3u, 0x00171616u,
    0x00000001u, 0x00000003u, 0x00000004u, 0x0000000au, 0x0000001fu, 0x0000002eu, 0x00000045u,
    0x000000c9u, 0x0000011bu, 0x000002a4u, 0x0000079au, 0x00000b67u, 0x0000101eu, 0x0000302du,
    0x00004041u, 0x0000a0c3u, 0x0001f104u, 0x0002e28au, 0x000457dfu, 0x000c9baeu, 0x0011a105u,
    0x00000001u, 0x00000002u, 0x00000004u, 0x0000000du, 0x0000001fu, 0x0000003bu, 0x0000005eu,
    0x000000b9u, 0x0000015au, 0x000003f4u, 0x00000685u, 0x00000d0fu, 0x0000115bu, 0x000023f6u,
    0x00004681u, 0x0000dd02u, 0x0001e144u, 0x000393cdu, 0x0005a6dfu, 0x000b4dbbu, 0x0014401eu,
    0x00000001u, 0x00000002u, 0x00000006u, 0x0000000cu, 0x00000013u, 0x00000024u, 0x0000006au,
    0x000000dfu, 0x00000107u, 0x0000020eu, 0x00000615u, 0x00000c28u, 0x00001379u, 0x000024fbu,
    0x00006b6du, 0x0000ddd1u, 0x00010012u, 0x00020026u, 0x0006006cu, 0x000c00d3u, 0x00130114u,
    0x00000001u, 0x00000003u, 0x00000005u, 0x0000000bu, 0x0000001au, 0x00000029u, 0x0000007cu,
    0x000000c7u, 0x0000017du, 0x000003c4u, 0x00000478u, 0x000008cfu, 0x00001e62u, 0x000021e6u,
    0x0000621eu, 0x0000e621u, 0x00011e63u, 0x000321e5u, 0x0005621bu, 0x000be62au, 0x001b1e79u,
    0x00000001u, 0x00000002u, 0x00000005u, 0x0000000au, 0x00000011u, 0x00000024u, 0x00000048u,
    0x000000b4u, 0x0000016eu, 0x00000279u, 0x00000410u, 0x00000826u, 0x0000144du, 0x000028beu,
    0x0000457fu, 0x0000925du, 0x00012458u, 0x0002d892u, 0x0005ad23u, 0x0009cec7u, 0x0010016fu,
    0x00000001u, 0x00000002u, 0x00000005u, 0x0000000au, 0x00000014u, 0x0000002bu, 0x00000056u,
    0x0000008eu, 0x0000011cu, 0x0000021au, 0x00000457u, 0x0000088cu, 0x00001519u, 0x00002a10u,
    0x00005443u, 0x0000a4a7u, 0x00014d4fu, 0x0002129eu, 0x0004255fu, 0x0008cebdu, 0x00101518u,
    0x00000001u, 0x00000002u, 0x00000007u, 0x0000000du, 0x00000019u, 0x00000029u, 0x00000051u,
    0x000000dau, 0x000001ccu, 0x0000039bu, 0x0000044eu, 0x000008fcu, 0x00001d83u, 0x00003765u,
    0x000061cau, 0x0000af94u, 0x00015c50u, 0x000354d8u, 0x000749cbu, 0x000eff96u, 0x00101c57u,
    0x00000001u, 0x00000002u, 0x00000005u, 0x00000008u, 0x00000010u, 0x00000036u, 0x00000079u,
    0x000000c4u, 0x000001eau, 0x000003b5u, 0x000005feu, 0x00000b89u, 0x00001192u, 0x00002b73u,
    0x00005011u, 0x0000f034u, 0x0001b07cu, 0x0003e8ccu, 0x00060dfau, 0x000d1f83u, 0x0011b187u,
    0x00000001u, 0x00000002u, 0x00000004u, 0x0000000cu, 0x0000001au, 0x00000035u, 0x00000069u,
    0x000000d4u, 0x0000012bu, 0x00000290u, 0x00000547u, 0x00000a4au, 0x00001472u, 0x000038e3u,
    0x00007946u, 0x0000e648u, 0x0001c876u, 0x00038cefu, 0x0005195cu, 0x0009227du, 0x0011dc1fu,
    0x00000001u, 0x00000003u, 0x00000005u, 0x0000000au, 0x0000001fu, 0x00000031u, 0x00000047u,
    0x000000ccu, 0x000001f0u, 0x00000284u, 0x000005a9u, 0x00000e7au, 0x0000101bu, 0x00002438u,
    0x0000685du, 0x0000ecf7u, 0x000161a8u, 0x0003f679u, 0x0006d81eu, 0x00092c32u, 0x00117042u,
    0x00000001u, 0x00000003u, 0x00000006u, 0x00000009u, 0x0000001cu, 0x00000023u, 0x00000042u,
    0x000000c5u, 0x0000018fu, 0x00000255u, 0x0000073fu, 0x000008a1u, 0x00001007u, 0x0000300au,
    0x0000601au, 0x0000902au, 0x0001c05eu, 0x000230e6u, 0x000421cdu, 0x000c5290u, 0x0018f6b0u,
    0x00000001u, 0x00000002u, 0x00000004u, 0x0000000fu, 0x00000015u, 0x0000002au, 0x00000059u,
    0x000000b9u, 0x00000178u, 0x0000033au, 0x000004beu, 0x000008b1u, 0x00001124u, 0x0000238eu,
    0x000045d7u, 0x0000fbaeu, 0x000145d6u, 0x00028bacu, 0x0005c5d2u, 0x000b4ba3u, 0x001685c7u,
    0x00000001u, 0x00000003u, 0x00000004u, 0x0000000bu, 0x0000001bu, 0x00000023u, 0x00000062u,
    0x000000a1u, 0x000001a5u, 0x0000036eu, 0x000005b5u, 0x00000d56u, 0x000015b4u, 0x00003d55u,
    0x000055b0u, 0x00008d5eu, 0x0001e5abu, 0x0002bd7du, 0x0007c5c9u, 0x0008addcu, 0x001d946cu,
    0x00000001u, 0x00000002u, 0x00000004u, 0x0000000fu, 0x0000001cu, 0x00000028u, 0x0000006fu,
    0x000000e6u, 0x000001f1u, 0x0000020au, 0x00000551u, 0x00000ff0u, 0x00001548u, 0x00002fd5u,
    0x0000553fu, 0x0000df14u, 0x000194bdu, 0x00025dd0u, 0x00076072u, 0x000c30ccu, 0x0018619au,
    0x00000001u, 0x00000003u, 0x00000004u, 0x0000000fu, 0x00000016u, 0x00000026u, 0x0000006cu,
    0x000000b6u, 0x00000182u, 0x00000207u, 0x0000074bu, 0x00000fd9u, 0x00001730u, 0x00003f4au,
    0x000056dau, 0x0000cdf4u, 0x00013005u, 0x0002a00cu, 0x0007e012u, 0x0009f029u, 0x001f807au,
    0x00000001u, 0x00000002u, 0x00000005u, 0x0000000au, 0x00000019u, 0x0000002fu, 0x00000075u,
    0x000000ddu, 0x000001e7u, 0x000003a9u, 0x00000438u, 0x00000c0bu, 0x000015dbu, 0x00002faau,
    0x000041ffu, 0x00008384u, 0x0001c448u, 0x00025cdcu, 0x0006d425u, 0x000f0c2cu, 0x001965b2u,
    0x00000001u, 0x00000003u, 0x00000007u, 0x0000000du, 0x0000001du, 0x0000003cu, 0x00000073u,
    0x00000082u, 0x00000184u, 0x0000038au, 0x00000690u, 0x00000ea1u, 0x00001e4fu, 0x00003971u,
    0x00004006u, 0x0000c00eu, 0x0001c01au, 0x00034031u, 0x0007406eu, 0x000f00beu, 0x001cc1f7u};

/* The 32 bits of x in reverse order. */
FL_FN uint fl_reverse_bits(uint x) {
#ifdef __cplusplus
  x = __builtin_bswap32(x);
  x = ((x >> 1u) & 0x55555555u) | ((x & 0x55555555u) << 1u);
  x = ((x >> 2u) & 0x33333333u) | ((x & 0x33333333u) << 2u);
  return ((x >> 4u) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4u);
#else
  return bitfieldReverse(x);
#endif
}

/* An Owen scramble of a bit-reversed value: each bit flipped by a hash of
 * the bits below it (the more significant ones of the value), which is
 * Owen's nested uniform scramble. Laine and Karras' construction with the
 * constants of Vegdahl's improved hash (as Cycles' reversed_bit_owen): every
 * step is an odd multiply, an add, or an xor with an even multiple. */
FL_FN uint fl_owen_reversed(uint n, uint seed) {
  n ^= n * 0x3d20adeau;
  n += seed;
  n *= (seed >> 16u) | 1u;
  n ^= n * 0x05526c56u;
  n ^= n * 0x53a22864u;
  return n;
}

/* The bits of a 32-bit word mixed (Wellons' lowbias32): seeds of the four
 * dimensions of a group from its seed. */
FL_FN uint fl_hash_uint(uint x) {
  x ^= x >> 16u;
  x *= 0x21f0aaadu;
  x ^= x >> 15u;
  x *= 0x735a2d97u;
  x ^= x >> 15u;
  return x;
}

/* The sample index shuffled by group seed `seed` (a nested uniform scramble
 * of its bits, the higher scrambling the lower) and masked to [0, mask]:
 * for mask + 1 a power of two, a permutation of [0, mask + 1) that maps
 * every aligned range [k 2^j, (k + 1) 2^j) onto one. */
FL_FN uint sobol_shuffled_index(uint index, uint seed, uint mask) {
  return fl_reverse_bits(fl_owen_reversed(fl_reverse_bits(index), seed)) & mask;
}

/* Position of the lowest set bit of x != 0. */
FL_FN uint fl_lowest_bit(uint x) {
#ifdef __cplusplus
  return uint(__builtin_ctz(x));
#else
  return uint(findLSB(x));
#endif
}

/* Column k of Sobol dimension d, bit-reversed. */
FL_FN uint sobol_column(uint d, uint k) {
  return d == 0u ? (1u << k) : fl_sobol_columns[(d - 1u) * FL_SOBOL_BITS + k];
}

/* Sobol dimensions `dims` of point `index` < 2^FL_SOBOL_BITS, bit-reversed
 * (bit 0 the most significant bit of the value): one step per set bit. */
FL_FN uvec4 sobol_reversed4(uint index, uvec4 dims) {
  uvec4 r = uvec4(0u);
  for (uint i = index; i != 0u; i &= i - 1u) {
    uint k = fl_lowest_bit(i);
    r.x ^= sobol_column(dims.x, k);
    r.y ^= sobol_column(dims.y, k);
    r.z ^= sobol_column(dims.z, k);
    r.w ^= sobol_column(dims.w, k);
  }
  return r;
}

/* The Sobol dimensions of each group of a pattern: the primary pattern's
 * (see the file comment), in the order of what matters most to a pixel's
 * noise where a glossy highlight or a shadow edge crosses it: the pixel
 * position (0, 1), the first lobe (2-4: GGX and the cosine take 2-3, Fast
 * Lerp's lobe weight 2 and its cosine 3-4), the point on the light (5, 6),
 * the light pick (7), the lerp jitter (8), the lens (9, 10), the first
 * roulette (11), then the second vertex's lobe (15-17; with the first
 * lobe's (2, 3) its (15, 16) is a (t, m, 4)-net, t = 2-5 for m = 4-12, and
 * it measured less noisy on chalk than 12-14), its point on the light (12,
 * 13), pick (14), lerp jitter (18) and roulette (19); dimensions 0-3 for
 * every other group. On the standard scene at 48 x 48 pixels, 64 spp, the
 * joint pattern of the first vertex has 0.61-0.97x the sphere's variance
 * of one 4D pattern per group over the nine materials (README, the
 * standard benchmark); cpp_kernel/README (Random numbers) has the second
 * vertex's figures. */
FL_FN uvec4 sampler_group_dims(uint group) {
  if (group == 0u) return uvec4(0u, 1u, 9u, 10u);
  if (group == 1u) return uvec4(2u, 3u, 4u, 11u);
  if (group == 2u) return uvec4(5u, 6u, 7u, 8u);
  if (group == 3u) return uvec4(15u, 16u, 17u, 19u);
  if (group == 4u) return uvec4(12u, 13u, 14u, 18u);
  return uvec4(0u, 1u, 2u, 3u);
}

/* The bits that probe k < FL_SAMPLER_MAX_PROBES flips in the first BSDF
 * group's words: the four lobes of a sample (the path's and the probes')
 * take the two leading bits of (x, y, z) from points 0-3 of a digital net,
 * (y, z) = Sobol dimensions (0, 1) (a (0, 2, 2)-net) and x = z, so that a
 * sample's four directions lie in four strata of each uniform and of the
 * pair (y, z), and each is as stratified against the pixel position as the
 * path's own lobe (a flip of leading bits is a digital shift, which keeps
 * every net); probes 3-6 flip the third bit as well, so that up to eight
 * lobes lie in eight strata of each uniform. w (roulette) is not flipped:
 * probes do not read it. */
FL_FN uvec4 sampler_probe_flip(uint k) {
  uint j = k + 1u;
  uint b0 = j & 1u;
  uint b1 = (j >> 1u) & 1u;
  uint rest = (j >> 2u) << 29u;
  uint d0 = (b0 << 31u) | (b1 << 30u) | rest;        /* Sobol dimension 0: 0, 1/2, 1/4, 3/4 */
  uint d1 = ((b0 ^ b1) << 31u) | (b1 << 30u) | rest; /* dimension 1: 0, 1/2, 3/4, 1/4 */
  return uvec4(d1, d0, d1, 0u);
}

/* The four scrambled words of one group, uniforms times 2^32: Owen-scrambled
 * Sobol point `index` (global sample index, masked to [0, mask]) of the
 * pattern of (pixel, seed) for the primary groups, of (pixel, group, seed)
 * for the others; each dimension scrambled by its own seed. */
FL_FN uvec4 sobol_words4(uint pixel, uint index, uint group, uint seed_lo, uint seed_hi,
                         uint mask) {
  uint pattern = group < FL_SAMPLER_PRIMARY_GROUPS ? 0u : group;
  uvec4 seeds = rng_pcg4d(uvec4(pixel, pattern, seed_lo, seed_hi ^ 0x5ab1e5u));
  uvec4 dims = sampler_group_dims(group);
  uvec4 r = sobol_reversed4(sobol_shuffled_index(index, seeds.x, mask), dims);
  uvec4 h = uvec4(fl_hash_uint(seeds.y ^ dims.x), fl_hash_uint(seeds.z ^ dims.y),
                  fl_hash_uint(seeds.w ^ dims.z), fl_hash_uint(seeds.y ^ seeds.w ^ dims.w));
  return uvec4(
      fl_reverse_bits(fl_owen_reversed(r.x, h.x)), fl_reverse_bits(fl_owen_reversed(r.y, h.y)),
      fl_reverse_bits(fl_owen_reversed(r.z, h.z)), fl_reverse_bits(fl_owen_reversed(r.w, h.w)));
}

/* Four uniforms of one group: sobol_words4's, the probe groups' those of
 * the first BSDF group flipped by sampler_probe_flip. */
FL_FN vec4 sobol_uniform4(uint pixel, uint index, uint group, uint seed_lo, uint seed_hi,
                          uint mask) {
  bool probe = group >= FL_SAMPLER_GROUP_PROBE;
  uvec4 w =
      sobol_words4(pixel, index, probe ? FL_SAMPLER_GROUP_BSDF : group, seed_lo, seed_hi, mask);
  if (probe) w = w ^ sampler_probe_flip(group - FL_SAMPLER_GROUP_PROBE);
  return vec4(rng_to_unit_float(w.x), rng_to_unit_float(w.y), rng_to_unit_float(w.z),
              rng_to_unit_float(w.w));
}

/* Mask of the shuffled Sobol index for a render of `total` samples:
 * next power of two at or above it, minus one, at most 2^FL_SOBOL_BITS - 1
 * (the table's index bits). */
FL_FN uint sobol_index_mask(uint total) {
  uint n = 1u;
  while (n < total && n < (1u << FL_SOBOL_BITS)) n <<= 1u;
  return n - 1u;
}

/* What a path needs to draw its uniforms. */
struct Sampler {
  uint pixel;
  uint index; /* the global sample index in the frame */
  uint seed_lo;
  uint seed_hi;
  uint kind;       /* FL_SAMPLER_SOBOL or FL_SAMPLER_RANDOM */
  uint index_mask; /* sobol_index_mask(the render's total samples) */
};

/* The named dimensions of each group. */
struct CameraDims {
  vec2 film; /* position in the pixel (the box pixel filter) */
  vec2 lens; /* point on the lens (integrator.h camera_ray, depth of field) */
};

struct BsdfDims {
  vec3 bsdf;      /* the material's sampling uniforms */
  float roulette; /* Russian roulette after this bounce */
};

struct LightDims {
  vec2 position;     /* point on the picked light */
  float pick;        /* which light */
  float lerp_jitter; /* node jitter of the lerp density estimate of f cos */
};

FL_FN Sampler sampler_make(uint kind, uint pixel, uint index, uint seed_lo, uint seed_hi,
                           uint index_mask) {
  Sampler s;
  s.pixel = pixel;
  s.index = index;
  s.seed_lo = seed_lo;
  s.seed_hi = seed_hi;
  s.kind = kind;
  s.index_mask = index_mask;
  return s;
}

/* The four uniforms of group `group` of the sample. */
FL_FN vec4 sampler_group(Sampler s, uint group) {
  if (s.kind == FL_SAMPLER_RANDOM)
    return rng_uniform4(s.pixel, s.index * FL_SAMPLER_GROUPS_PER_SAMPLE + group, s.seed_lo,
                        s.seed_hi);
  return sobol_uniform4(s.pixel, s.index, group, s.seed_lo, s.seed_hi, s.index_mask);
}

FL_FN CameraDims sampler_camera(Sampler s) {
  vec4 u = sampler_group(s, FL_SAMPLER_GROUP_CAMERA);
  CameraDims d;
  d.film = vec2(u.x, u.y);
  d.lens = vec2(u.z, u.w);
  return d;
}

/* The BSDF dimensions of path vertex `bounce`. */
FL_FN BsdfDims sampler_bsdf(Sampler s, uint bounce) {
  vec4 u = sampler_group(s, FL_SAMPLER_GROUP_BSDF + FL_SAMPLER_GROUPS_PER_BOUNCE * bounce);
  BsdfDims d;
  d.bsdf = vec3(u.x, u.y, u.z);
  d.roulette = u.w;
  return d;
}

/* The uniforms of the first vertex's extra BSDF sample k of direct light. */
FL_FN BsdfDims sampler_probe(Sampler s, uint k) {
  vec4 u = sampler_group(s, FL_SAMPLER_GROUP_PROBE + k);
  BsdfDims d;
  d.bsdf = vec3(u.x, u.y, u.z);
  d.roulette = u.w;
  return d;
}

/* The light-sampling dimensions of path vertex `bounce`. */
FL_FN LightDims sampler_light(Sampler s, uint bounce) {
  vec4 u = sampler_group(s, FL_SAMPLER_GROUP_LIGHT + FL_SAMPLER_GROUPS_PER_BOUNCE * bounce);
  LightDims d;
  d.position = vec2(u.x, u.y);
  d.pick = u.z;
  d.lerp_jitter = u.w;
  return d;
}

FL_NAMESPACE_END

#ifdef __cplusplus
static_assert(FL_SAMPLER_GROUP_LIGHT + FL_SAMPLER_GROUPS_PER_BOUNCE * FL_SAMPLER_MAX_BOUNCES <
                  FL_SAMPLER_GROUPS_PER_SAMPLE,
              "the last vertex's groups must fit in a sample's");
static_assert(FL_SAMPLER_GROUP_LIGHT + FL_SAMPLER_GROUPS_PER_BOUNCE * FL_SAMPLER_MAX_BOUNCES <
                      FL_SAMPLER_GROUP_PROBE &&
                  FL_SAMPLER_GROUP_PROBE + FL_SAMPLER_MAX_PROBES <= FL_SAMPLER_GROUPS_PER_SAMPLE,
              "the probe groups lie after every vertex's groups, within a sample's");
static_assert(uint64_t(FL_SAMPLER_MAX_SAMPLES) * FL_SAMPLER_GROUPS_PER_SAMPLE == (1ull << 32),
              "the random sampler's key word holds every (sample, group)");
static_assert(FL_SAMPLER_MAX_SAMPLES <= (1u << FL_SOBOL_BITS),
              "every shuffled Sobol index of a render has its columns in the table");
static_assert(FL_SOBOL_COLUMNS == (FL_SOBOL_DIMS - 1u) * FL_SOBOL_BITS,
              "the table holds every column of dimensions 1 .. FL_SOBOL_DIMS - 1");
static_assert(FL_SOBOL_DIMS % 4u == 0u, "sobol_points reads the table four dimensions at a time");
static_assert(FL_SAMPLER_GROUP_LIGHT + FL_SAMPLER_GROUPS_PER_BOUNCE + 1u ==
                  FL_SAMPLER_PRIMARY_GROUPS,
              "the primary groups are the camera and the first two vertices' groups");
static_assert(FL_SAMPLER_MAX_PROBES <= 7u, "sampler_probe_flip numbers the probes in three bits");
#endif

#endif /* FASTLERP_SAMPLER_H */
