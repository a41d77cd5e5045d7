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
//
// A vertex's light connections and its continuation share (theta_i, h), so
// the record holds each vertex once, followed by its outgoing directions:
// replay prepares the BCSDF once per vertex (BcsdfVertex) and once per
// parameter vector (BcsdfParams), and evaluates only what depends on omega_o
// per direction. Angles are stored as sines and cosines, which is all the
// BCSDF needs of them.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glog/logging.h>

#include "render/bcsdf.h"

namespace hairceres {

struct PathOp {
  enum Kind : uint8_t {
    kVertex,    // a fibre vertex: the directions that follow leave it
    kConnect,   // estimate += throughput * S(direction) * factor
    kContinue,  // throughput *= S(direction) * factor
    kEmit,      // estimate += throughput * factor (light reached with no BCSDF)
    kPathEnd,   // throughput = 1: the next path starts
  };
  struct Vertex {
    double sin_theta_i, cos_theta_i, h;
  };
  struct Direction {
    double sin_theta_o, cos_theta_o, phi;
  };

  Kind kind;
  union {
    Vertex vertex;        // kVertex
    Direction direction;  // kConnect, kContinue
  };
  double factor = 0.0;  // kConnect, kContinue, kEmit

  static PathOp AtVertex(double theta_i, double h) {
    PathOp op(kVertex);
    op.vertex = {std::sin(theta_i), std::cos(theta_i), h};
    return op;
  }
  static PathOp Connect(double theta_o, double phi, double factor) {
    return Toward(kConnect, theta_o, phi, factor);
  }
  static PathOp Continue(double theta_o, double phi, double factor) {
    return Toward(kContinue, theta_o, phi, factor);
  }
  static PathOp Emit(double factor) {
    PathOp op(kEmit);
    op.factor = factor;
    return op;
  }
  static PathOp PathEnd() { return PathOp(kPathEnd); }

 private:
  explicit PathOp(Kind k) : kind(k), vertex{0.0, 0.0, 0.0} {}
  static PathOp Toward(Kind k, double theta_o, double phi, double factor) {
    PathOp op(k);
    op.direction = {std::sin(theta_o), std::cos(theta_o), phi};
    op.factor = factor;
    return op;
  }
};

// All paths of one pixel.
struct PathRecord {
  std::vector<PathOp> ops;
  int num_paths = 0;

  void Clear() {
    ops.clear();
    num_paths = 0;
  }
  // Ends the path being recorded. Its trailing continuations (and their
  // vertices) only update a throughput that no light connection or emission
  // reads: they are dropped, which leaves every estimate exactly as it was
  // (in a dense groom about a third of all vertices are such).
  void EndPath() {
    while (!ops.empty() &&
           (ops.back().kind == PathOp::kContinue || ops.back().kind == PathOp::kVertex)) {
      ops.pop_back();
    }
    ops.push_back(PathOp::PathEnd());
  }
};

// The pixel's estimate at prepared parameters: double for radiance, a Jet for
// the radiance and its derivatives in one pass (forward mode along each path).
template <typename T>
T ReplayPath(const PathRecord& record, const BcsdfParams<T>& params) {
  T estimate(0.0);
  T throughput(1.0);
  const std::vector<PathOp>& ops = record.ops;
  for (size_t i = 0; i < ops.size();) {
    const PathOp& op = ops[i++];
    switch (op.kind) {
      case PathOp::kVertex: {
        const BcsdfVertex<T> vertex =
            PrepareBcsdfVertex(params, op.vertex.sin_theta_i, op.vertex.cos_theta_i, op.vertex.h);
        for (; i < ops.size() && (ops[i].kind == PathOp::kConnect ||
                                  ops[i].kind == PathOp::kContinue);
             ++i) {
          const PathOp& out = ops[i];
          const T value = EvaluateBcsdf(vertex, out.direction.sin_theta_o,
                                        out.direction.cos_theta_o, out.direction.phi)
                              .total;
          if (out.kind == PathOp::kConnect) {
            estimate = estimate + throughput * value * out.factor;
          } else {
            throughput = throughput * value * out.factor;
          }
        }
        break;
      }
      case PathOp::kConnect:
      case PathOp::kContinue:
        LOG(FATAL) << "path record: a direction without its vertex";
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

template <typename T>
T ReplayPath(const PathRecord& record, const FurParams<T>& p, const BcsdfConfig& config) {
  return ReplayPath(record, PrepareBcsdfParams(p, config));
}

}  // namespace hairceres
