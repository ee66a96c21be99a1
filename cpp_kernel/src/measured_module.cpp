// Measured BRDFs on the CPU (fastlerp_kernel._core): the block of measured.h
// built from a MERL table (the float table and its sampling tables), and the
// sampler, its density and the lookup over such a block for the tests.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "fastlerp/measured.h"
#include "fastlerp/rng.h"
#include "numpy_arrays.h"

namespace nb = nanobind;
using namespace fastlerp;

namespace {

using TableIn = nb::ndarray<const double, nb::shape<3, 90, 90, 180>, nb::c_contig, nb::device::cpu>;
using BlockIn = nb::ndarray<const float, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Vec3In = nb::ndarray<const float, nb::shape<3>, nb::c_contig, nb::device::cpu>;
using DirsIn = nb::ndarray<const float, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;

KernelGlobals block_globals(const float *block) {
  KernelGlobals kg{};
  kg.measured = block;
  return kg;
}

// CDF of `mass` mixed with FL_MEASURED_FLOOR of a uniform one, written to out;
// the last entry is exactly 1.
void write_cdf(const std::vector<double> &mass, float *out) {
  double total = 0.0;
  for (double x : mass) total += x;
  size_t n = mass.size();
  double acc = 0.0;
  for (size_t i = 0; i < n; ++i) {
    double p =
        total > 0.0 ? (1.0 - FL_MEASURED_FLOOR) * mass[i] / total + FL_MEASURED_FLOOR / n : 1.0 / n;
    acc += p;
    out[i] = float(acc);
  }
  out[n - 1] = 1.0f;
}

// Bin b's tables (measured.h): cell masses f_avg cos_i 4 (wo.h) Omega at 2 x 2
// points a cell, wo at the bin's centre in the xz plane.
void build_bin(const KernelGlobals &kg, uint32_t b, float *out) {
  const uint32_t nk = FL_MEASURED_THETA_H, nm = FL_MEASURED_PHI_H_BINS;
  float theta_o = float(b) / float(FL_MEASURED_THETA_O_BINS - 1) * FL_MEASURED_THETA_O_LAST;
  vec3 o(std::sin(theta_o), 0.0f, std::cos(theta_o));
  std::vector<double> marginal(nk), row(nm);
  for (uint32_t k = 0; k < nk; ++k) {
    float omc0 = measured_edge_omc(k), omc1 = measured_edge_omc(k + 1);
    double omega = double(omc1 - omc0) * FL_PI / nm;
    for (uint32_t m = 0; m < nm; ++m) {
      double sum = 0.0;
      for (float sa : {0.25f, 0.75f}) {
        float omc = omc0 + sa * (omc1 - omc0);
        float sin_h = std::sqrt(std::max(0.0f, omc * (2.0f - omc)));
        for (float sb : {0.25f, 0.75f}) {
          float phi = (float(m) + sb) * FL_PI / nm;
          vec3 h(sin_h * std::cos(phi), sin_h * std::sin(phi), 1.0f - omc);
          float oh = dot(o, h);
          vec3 i = 2.0f * oh * h - o;
          if (oh > 0.0f && i.z > 0.0f) sum += double(measured_eval(kg, 0u, o, i)) * 4.0 * oh;
        }
      }
      row[m] = sum / 4.0 * omega;
    }
    double total = 0.0;
    for (double x : row) total += x;
    marginal[k] = total;
    write_cdf(row, out + nk + k * nm);
  }
  write_cdf(marginal, out);
}

// measured.h's block of the scaled MERL table: float32 (FL_MEASURED_FLOATS,).
nb::ndarray<nb::numpy, float> measured_block(const TableIn &table) {
  std::vector<float> block(FL_MEASURED_FLOATS);
  const double *t = table.data();
  {
    nb::gil_scoped_release release;
    for (size_t i = 0; i < FL_MEASURED_SAMPLING; ++i) {
      // keep "missing" (negative) distinct from a value that rounds to -0
      block[i] = t[i] < 0.0 ? -1.0f : float(t[i]);
    }
    KernelGlobals kg = block_globals(block.data());
    for (uint32_t b = 0; b < FL_MEASURED_THETA_O_BINS; ++b)
      build_bin(kg, b, block.data() + FL_MEASURED_SAMPLING + b * FL_MEASURED_BIN);
  }
  return to_numpy(std::move(block), {size_t(FL_MEASURED_FLOATS)});
}

const float *check_block(const BlockIn &block) {
  if (block.shape(0) != FL_MEASURED_FLOATS)
    throw nb::value_error("block must hold FL_MEASURED_FLOATS floats (measured_block)");
  return block.data();
}

// Every field of `count` samples of the block at wo: (wi, pdf, weight, flags).
nb::tuple measured_sample_records(const BlockIn &block, const Vec3In &wo_in, int64_t count,
                                  uint64_t seed) {
  if (count <= 0) throw nb::value_error("count must be positive");
  KernelGlobals kg = block_globals(check_block(block));
  vec3 wo(wo_in(0), wo_in(1), wo_in(2));
  SampleArrays out{size_t(count)};
  {
    nb::gil_scoped_release release;
    for (int64_t i = 0; i < count; ++i) {
      vec4 u = rng_uniform4(uint32_t(i), 0u, uint32_t(seed), uint32_t(seed >> 32));
      out.set(size_t(i), measured_sample(kg, 0u, wo, vec3(u.x, u.y, u.z)));
    }
  }
  return std::move(out).to_tuple();
}

// (pdf (n,), f (n, 3)) of the block at wo and each of dirs.
nb::tuple measured_pdf_f(const BlockIn &block, const Vec3In &wo_in, const DirsIn &dirs) {
  KernelGlobals kg = block_globals(check_block(block));
  vec3 wo(wo_in(0), wo_in(1), wo_in(2));
  size_t n = dirs.shape(0);
  std::vector<float> pdf(n), f(3 * n);
  const float *d = dirs.data();
  {
    nb::gil_scoped_release release;
    for (size_t i = 0; i < n; ++i) {
      vec3 wi(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
      pdf[i] = measured_pdf(kg, 0u, wo, wi);
      bool flip = wo.z < 0.0f;
      vec3 v = measured_f(kg, 0u, fl_flip_z(wo, flip), fl_flip_z(wi, flip));
      f[3 * i] = v.x, f[3 * i + 1] = v.y, f[3 * i + 2] = v.z;
    }
  }
  return nb::make_tuple(to_numpy(std::move(pdf), {n}), to_numpy(std::move(f), {n, 3}));
}

}  // namespace

void bind_measured(nb::module_ &m) {
  m.attr("MEASURED_FLOATS") = FL_MEASURED_FLOATS;
  m.attr("MEASURED_SAMPLING") = FL_MEASURED_SAMPLING;
  m.def("measured_block", &measured_block, nb::arg("table"));
  m.def("measured_sample_records", &measured_sample_records, nb::arg("block"), nb::arg("wo"),
        nb::arg("count"), nb::arg("seed"));
  m.def("measured_pdf_f", &measured_pdf_f, nb::arg("block"), nb::arg("wo"), nb::arg("dirs"));
}
