// Replayable records of traced paths. The geometry and the lights are fixed
// and sampling pdfs are held at the parameters the paths were traced with, so
// a pixel's estimate is a polynomial in BCSDF values with fixed coefficients:
//
//   I = (1/N) sum_paths [ e + sum_k (prod_{j<k} S(q_j) c_j) sum_{t at k} S(q_t) C_t ]
//
// with q the BCSDF arguments at each vertex, c_j = cos(theta_i) / pdf of the
// continuation and C_t the parameter-free factor of a light connection (light
// radiance, MIS weight, cos / pdf). Replaying it at other parameters traces no
// ray; at the tracing parameters it is the render itself (one code path).
#pragma once

#include <cstdint>
#include <vector>

#include "render/bcsdf.h"

namespace hairceres {

struct PathOp {
  enum Kind : uint8_t {
    kConnect,   // estimate += throughput * S(query) * factor
    kContinue,  // throughput *= S(query) * factor
    kEmit,      // estimate += throughput * factor (light reached with no BCSDF)
    kPathEnd,   // throughput = 1: the next path starts
  };
  BcsdfQuery query;
  double factor;
  Kind kind;
};

// All paths of one pixel.
struct PathRecord {
  std::vector<PathOp> ops;
  int num_paths = 0;

  void Clear() {
    ops.clear();
    num_paths = 0;
  }
};

// The pixel's estimate at parameters p: double for radiance, a Jet for the
// radiance and its derivatives in one pass (forward mode along each path).
template <typename T>
T ReplayPath(const PathRecord& record, const FurParams<T>& p, const BcsdfConfig& config) {
  T estimate(0.0);
  T throughput(1.0);
  for (const PathOp& op : record.ops) {
    switch (op.kind) {
      case PathOp::kConnect:
        estimate = estimate + throughput * EvaluateBcsdf(p, op.query, config).total * op.factor;
        break;
      case PathOp::kContinue:
        throughput = throughput * EvaluateBcsdf(p, op.query, config).total * op.factor;
        break;
      case PathOp::kEmit:
        estimate = estimate + throughput * op.factor;
        break;
      case PathOp::kPathEnd:
        throughput = T(1.0);
        break;
    }
  }
  return record.num_paths > 0 ? estimate / double(record.num_paths) : estimate;
}

}  // namespace hairceres
