// Binned SAH (Wald 2007, "On fast Construction of SAH-based Bounding Volume
// Hierarchies", section 3) over centroids, 32 bins per axis; the two halves
// of a large node are built in parallel. Bin positions, extents and areas are
// computed in double, so that any finite float input (subnormal extents, boxes
// spanning -FLT_MAX..FLT_MAX) gives finite costs and a bin index in range.
#include "bvh_build.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>
#include <system_error>
#include <thread>

namespace fastlerp {
namespace {

constexpr int kBins = 32;
constexpr int kMaxLeaf = 8;
constexpr int kMaxDepth = FL_BVH_STACK_SIZE - 4;
constexpr size_t kParallelMin = 32768;

struct Box {
  float lo[3] = {INFINITY, INFINITY, INFINITY};
  float hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  void grow(const float *p) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  void grow(const Box &b) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], b.lo[k]);
      hi[k] = std::max(hi[k], b.hi[k]);
    }
  }
  double area() const {  // at most 6 * (2 FLT_MAX)^2: finite in double
    double d[3];
    for (int k = 0; k < 3; ++k) d[k] = std::max(0.0, double(hi[k]) - double(lo[k]));
    return 2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0]);
  }
};

// The bins of one axis over the centroid bounds [lo, lo + extent], extent > 0.
struct Binning {
  double lo, scale;
  Binning(float lo_, float hi_) : lo(lo_), scale(kBins / (double(hi_) - double(lo_))) {}
  int bin(float c) const {  // in [0, kBins): t is finite and >= 0 for c in the bounds
    double t = (double(c) - lo) * scale;
    return t < double(kBins - 1) ? (t > 0.0 ? int(t) : 0) : kBins - 1;
  }
};

struct BinaryNode {
  Box box;
  uint32_t left = 0, right = 0;   // children (interior)
  uint32_t first = 0, count = 0;  // prims (leaf when count > 0)
};

struct Builder {
  std::vector<Box> prim_box;
  std::vector<float> centroid;  // 3 per prim
  std::vector<uint32_t> order;
  std::vector<BinaryNode> nodes;
  std::atomic<uint32_t> next_node{0};
  std::atomic<int> max_depth{0};
  int spawn_depth = 0;

  Box bounds_of(size_t begin, size_t end, Box *centroid_box) const {
    Box b, c;
    for (size_t i = begin; i < end; ++i) {
      b.grow(prim_box[order[i]]);
      c.grow(&centroid[3 * order[i]]);
    }
    *centroid_box = c;
    return b;
  }

  void make_leaf(uint32_t id, size_t begin, size_t end) {
    nodes[id].first = uint32_t(begin);
    nodes[id].count = uint32_t(end - begin);
  }

  void build(uint32_t id, size_t begin, size_t end, int depth) {
    int seen = max_depth.load();
    while (depth > seen && !max_depth.compare_exchange_weak(seen, depth)) {
    }
    Box cbox;
    nodes[id].box = bounds_of(begin, end, &cbox);
    size_t n = end - begin;
    if (n == 1 || depth >= kMaxDepth) return make_leaf(id, begin, end);

    // Best split over the bins of every axis.
    int best_axis = -1, best_bin = 0;
    double best_cost = INFINITY;
    for (int axis = 0; axis < 3; ++axis) {
      if (!(cbox.hi[axis] > cbox.lo[axis])) continue;
      Binning bins(cbox.lo[axis], cbox.hi[axis]);
      Box bin_box[kBins];
      size_t bin_count[kBins] = {};
      for (size_t i = begin; i < end; ++i) {
        uint32_t p = order[i];
        int b = bins.bin(centroid[3 * p + axis]);
        bin_box[b].grow(prim_box[p]);
        bin_count[b]++;
      }
      // An empty bin leaves the sweeps' boxes, and so their areas, as they were.
      double right_area[kBins];
      size_t right_count[kBins];
      Box acc;
      size_t cnt = 0;
      double area = 0.0;
      for (int b = kBins - 1; b > 0; --b) {
        if (bin_count[b] > 0) {
          acc.grow(bin_box[b]);
          cnt += bin_count[b];
          area = acc.area();
        }
        right_area[b] = area;
        right_count[b] = cnt;
      }
      Box left;
      size_t left_count = 0;
      double left_area = 0.0;
      for (int b = 0; b < kBins - 1; ++b) {
        if (bin_count[b] > 0) {
          left.grow(bin_box[b]);
          left_count += bin_count[b];
          left_area = left.area();
        }
        if (left_count == 0 || right_count[b + 1] == 0) continue;
        double cost =
            left_area * double(left_count) + right_area[b + 1] * double(right_count[b + 1]);
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = axis;
          best_bin = b;
        }
      }
    }

    double parent_area = nodes[id].box.area();
    double leaf_cost = double(n);
    double split_cost = 1.0 + (parent_area > 0.0 ? best_cost / parent_area : double(n));
    if (n <= size_t(kMaxLeaf) && (best_axis < 0 || leaf_cost <= split_cost))
      return make_leaf(id, begin, end);

    size_t mid;
    if (best_axis >= 0) {
      int axis = best_axis;
      Binning bins(cbox.lo[axis], cbox.hi[axis]);
      auto it = std::partition(order.begin() + begin, order.begin() + end, [&](uint32_t p) {
        return bins.bin(centroid[3 * p + axis]) <= best_bin;
      });
      mid = size_t(it - order.begin());
    } else {
      mid = begin + n / 2;  // coincident centroids: halve by count
    }
    if (mid == begin || mid == end) mid = begin + n / 2;

    uint32_t left = next_node.fetch_add(2);
    nodes[id].left = left;
    nodes[id].right = left + 1;
    std::future<void> task;
    if (depth < spawn_depth && n >= kParallelMin) {
      try {
        task = std::async(std::launch::async,
                          [&, left, begin, mid, depth] { build(left, begin, mid, depth + 1); });
      } catch (const std::system_error &) {  // no thread to be had: build it here
      }
    }
    if (!task.valid()) build(left, begin, mid, depth + 1);
    build(left + 1, mid, end, depth + 1);
    if (task.valid()) task.get();
  }
};

void set_slot(BvhNode &out, bool slot_a, const BinaryNode &child, uint32_t index) {
  vec3 lo(child.box.lo[0], child.box.lo[1], child.box.lo[2]);
  vec3 hi(child.box.hi[0], child.box.hi[1], child.box.hi[2]);
  uint32_t count = child.count;
  uint32_t idx = count > 0 ? child.first : index;
  if (slot_a) {
    out.a_lo = lo, out.a_hi = hi, out.a_index = idx, out.a_count = count;
  } else {
    out.b_lo = lo, out.b_hi = hi, out.b_index = idx, out.b_count = count;
  }
}

}  // namespace

BvhBuildResult bvh_build(const float *corners, size_t count, int threads) {
  BvhBuildResult result;
  BvhNode empty{};
  if (count == 0) {
    result.nodes.push_back(empty);
    return result;
  }
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  Builder b;
  b.prim_box.resize(count);
  b.centroid.resize(3 * count);
  b.order.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const float *c = corners + 9 * i;
    Box box;
    box.grow(c);
    box.grow(c + 3);
    box.grow(c + 6);
    b.prim_box[i] = box;
    for (int k = 0; k < 3; ++k)  // halves first: lo + hi may overflow
      b.centroid[3 * i + k] = 0.5f * box.lo[k] + 0.5f * box.hi[k];
    b.order[i] = uint32_t(i);
  }
  b.nodes.resize(2 * count);
  b.next_node = 1;
  while ((1 << b.spawn_depth) < threads) b.spawn_depth++;
  b.build(0, 0, count, 0);
  result.depth = b.max_depth.load();

  // Flatten: every binary interior node becomes a two-slot node.
  const std::vector<BinaryNode> &bn = b.nodes;
  if (bn[0].count > 0) {
    BvhNode root = empty;
    set_slot(root, true, bn[0], 0);
    result.nodes.push_back(root);
  } else {
    std::vector<uint32_t> flat_index(b.next_node.load(), 0);
    std::vector<uint32_t> queue = {0};
    result.nodes.reserve(count / 2 + 1);
    for (size_t q = 0; q < queue.size(); ++q) {
      flat_index[queue[q]] = uint32_t(q);
      const BinaryNode &node = bn[queue[q]];
      for (uint32_t child : {node.left, node.right})
        if (bn[child].count == 0) queue.push_back(child);
    }
    result.nodes.resize(queue.size());
    for (size_t q = 0; q < queue.size(); ++q) {
      const BinaryNode &node = bn[queue[q]];
      BvhNode out = empty;
      set_slot(out, true, bn[node.left], flat_index[node.left]);
      set_slot(out, false, bn[node.right], flat_index[node.right]);
      result.nodes[q] = out;
    }
  }
  result.prim_order = std::move(b.order);
  return result;
}

}  // namespace fastlerp
