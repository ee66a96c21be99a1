// The light records (light_api.h) as Python sees them, for every binding that
// returns some (light_module.cpp's per-light records, render_module.cpp's
// scene records on the CPU and on a Vulkan device): one dict of arrays whose
// keys are the fields that the op fills.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <vector>

#include "fastlerp/light_api.h"
#include "numpy_arrays.h"

namespace fastlerp {

enum LightRecordField : uint32_t {
  kRecordWi = 1,
  kRecordRadiance = 2,
  kRecordDist = 4,  // the shadow-ray length of a sample
  kRecordT = 8,     // the same word: the distance of a hit (< 0: missed)
  kRecordPdf = 16,
  kRecordValid = 32,
  kRecordDelta = 64,
  kRecordIndex = 128,
  kRecordPmf = 256,
  kRecordPmfOfIndex = 512,
};

// The fields that light_record fills for op.
inline uint32_t light_record_fields(uint32_t op) {
  const uint32_t sample =
      kRecordWi | kRecordRadiance | kRecordDist | kRecordPdf | kRecordValid | kRecordDelta;
  const uint32_t pick = kRecordIndex | kRecordPmf | kRecordPmfOfIndex;
  switch (op) {
    case FL_LIGHT_OP_SAMPLE:
      return sample | pick;
    case FL_LIGHT_OP_SAMPLE_ONE:
      return sample;
    case FL_LIGHT_OP_PICK:
      return pick;
    case FL_LIGHT_OP_PICK_PMF:
      return kRecordPmf;
    case FL_LIGHT_OP_HIT_ONE:
      return kRecordT | kRecordPdf | kRecordRadiance;
    default:
      return kRecordRadiance;
  }
}

inline void check_light_op(uint32_t op) {
  if (op >= FL_LIGHT_OP_COUNT) throw nanobind::value_error("unknown light op");
}

// Field f of every record as an array of T, (n,).
template <typename T, typename F>
nanobind::ndarray<nanobind::numpy, T> light_record_column(const std::vector<LightRecord> &recs,
                                                          F LightRecord::*f) {
  std::vector<T> v(recs.size());
  for (size_t i = 0; i < recs.size(); ++i) v[i] = T(recs[i].*f);
  return to_numpy(std::move(v), {recs.size()});
}

inline nanobind::ndarray<nanobind::numpy, float> light_record_vec3s(
    const std::vector<LightRecord> &recs, vec3 LightRecord::*f) {
  std::vector<float> v(3 * recs.size());
  for (size_t i = 0; i < recs.size(); ++i) {
    const vec3 &x = recs[i].*f;
    v[3 * i] = x.x, v[3 * i + 1] = x.y, v[3 * i + 2] = x.z;
  }
  return to_numpy(std::move(v), {recs.size(), 3});
}

// {field: array (n,) or (n, 3)} of the records of op.
inline nanobind::dict light_records_dict(uint32_t op, const std::vector<LightRecord> &recs) {
  const uint32_t fields = light_record_fields(op);
  nanobind::dict out;
  if (fields & kRecordWi) out["wi"] = light_record_vec3s(recs, &LightRecord::wi);
  if (fields & kRecordRadiance) out["radiance"] = light_record_vec3s(recs, &LightRecord::radiance);
  if (fields & kRecordDist) out["dist"] = light_record_column<float>(recs, &LightRecord::dist);
  if (fields & kRecordT) out["t"] = light_record_column<float>(recs, &LightRecord::dist);
  if (fields & kRecordPdf) out["pdf"] = light_record_column<float>(recs, &LightRecord::pdf);
  if (fields & kRecordValid) out["valid"] = light_record_column<uint8_t>(recs, &LightRecord::valid);
  if (fields & kRecordDelta) out["delta"] = light_record_column<uint8_t>(recs, &LightRecord::delta);
  if (fields & kRecordIndex)
    out["index"] = light_record_column<uint32_t>(recs, &LightRecord::index);
  if (fields & kRecordPmf) out["pmf"] = light_record_column<float>(recs, &LightRecord::pmf);
  if (fields & kRecordPmfOfIndex)
    out["pmf_of_index"] = light_record_column<float>(recs, &LightRecord::pmf_of_index);
  return out;
}

}  // namespace fastlerp
