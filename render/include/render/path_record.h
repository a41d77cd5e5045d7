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

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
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

  // What a connection or emission reached: the LightType of its light (or
  // kBackground), for the energy tally of EffectEnergy.
  static constexpr uint8_t kBackground = 4;
  // A connection that a fibre occludes: recorded only by tracers that measure
  // the shadows' share (RenderSettings::record_occluded); it adds nothing.
  static constexpr uint8_t kOccluded = 1;

  Kind kind;
  uint8_t source = kBackground;  // kConnect, kEmit
  uint8_t flags = 0;             // kConnect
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
  static PathOp Connect(double theta_o, double phi, double factor,
                        uint8_t source = kBackground, uint8_t flags = 0) {
    PathOp op = Toward(kConnect, theta_o, phi, factor);
    op.source = source;
    op.flags = flags;
    return op;
  }
  static PathOp Continue(double theta_o, double phi, double factor) {
    return Toward(kContinue, theta_o, phi, factor);
  }
  static PathOp Emit(double factor, uint8_t source = kBackground) {
    PathOp op(kEmit);
    op.factor = factor;
    op.source = source;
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

// Where a render's light comes from, in the units of pixel values summed over
// the image: the total, and the part of it each effect carries. A lobe's (and
// the medulla's, i.e. both scattered lobes') energy is what would vanish
// without it: the paths' contributions minus those with its value removed at
// every vertex (for one-vertex paths the lobes' energies add up to the total).
struct EffectEnergy {
  static constexpr int kDepths = 16;  // the last bin holds all deeper vertices
  double total = 0.0;
  std::array<double, kNumLobes> lobes{};
  double medulla = 0.0;
  std::array<double, kDepths> depth{};   // contributions at the path's vertex d + 1
  std::array<double, 5> sources{};       // by LightType, then the background
  double shadowed = 0.0;  // blocked by fibres (recorded occluded connections only)
  uint64_t paths = 0;

  void Add(const EffectEnergy& o);
  // x / total, 0 for an empty image.
  double Share(double x) const { return total > 0.0 ? x / total : 0.0; }
};

// Accumulates one record's EffectEnergy during its replay (in double, from
// the scalar parts), scaled by 1 / num_paths like the estimate.
class EnergyTally {
 public:
  EnergyTally(EffectEnergy* energy, int num_paths)
      : energy_(energy), scale_(num_paths > 0 ? 1.0 / num_paths : 1.0) {
    energy_->paths += uint64_t(std::max(0, num_paths));
    StartPath();
  }
  void Vertex() { depth_ = std::min(depth_ + 1, EffectEnergy::kDepths); }
  // The full throughput and those without each lobe are multiplied in the
  // same order, so that a lobe whose value is 0 along a path loses exactly 0.
  template <typename T>
  void Direction(const PathOp& op, const BcsdfValue<T>& s) {
    const double total = ScalarPart(s.total);
    std::array<double, kNumLobes + 1> without;
    for (int k = 0; k < kNumLobes; ++k) without[k] = total - ScalarPart(s.lobes[k]);
    without[kNumLobes] = total - (ScalarPart(s.lobes[kLobeTTs]) + ScalarPart(s.lobes[kLobeTRTs]));
    if (op.kind == PathOp::kContinue) {
      throughput_ *= total * op.factor;
      for (int k = 0; k <= kNumLobes; ++k) throughput_without_[k] *= without[k] * op.factor;
      return;
    }
    const double full = throughput_ * (total * op.factor * scale_);
    if (op.flags & PathOp::kOccluded) {
      energy_->shadowed += full;
      return;
    }
    for (int k = 0; k <= kNumLobes; ++k) {
      without[k] = throughput_without_[k] * (without[k] * op.factor * scale_);
    }
    Contribution(op.source, full, without);
  }
  void Emit(const PathOp& op) {
    std::array<double, kNumLobes + 1> without;
    for (int k = 0; k <= kNumLobes; ++k) without[k] = throughput_without_[k] * (op.factor * scale_);
    Contribution(op.source, throughput_ * (op.factor * scale_), without);
  }
  void StartPath() {
    throughput_ = 1.0;
    throughput_without_.fill(1.0);
    depth_ = 0;
  }

 private:
  void Contribution(uint8_t source, double full, const std::array<double, kNumLobes + 1>& without) {
    energy_->total += full;
    for (int k = 0; k < kNumLobes; ++k) energy_->lobes[k] += full - without[k];
    energy_->medulla += full - without[kNumLobes];
    if (depth_ > 0) energy_->depth[depth_ - 1] += full;
    energy_->sources[std::min<int>(source, PathOp::kBackground)] += full;
  }

  EffectEnergy* energy_;
  double scale_;
  double throughput_ = 1.0;
  std::array<double, kNumLobes + 1> throughput_without_;  // last: both scattered lobes
  int depth_ = 0;
};

// The pixel's estimate at prepared parameters: double for radiance, a Jet for
// the radiance and its derivatives in one pass (forward mode along each path).
// With `energy`, the record's EffectEnergy is added to it. With `path_values`,
// each path's own contribution (not divided by the number of paths) is
// appended to it, in order: their spread is the estimate's own variance.
template <typename T>
T ReplayPath(const PathRecord& record, const BcsdfParams<T>& params,
             EffectEnergy* energy = nullptr, std::vector<T>* path_values = nullptr) {
  T path_start(0.0);  // the estimate when the current path began
  T estimate(0.0);
  T throughput(1.0);
  std::optional<EnergyTally> tally;
  if (energy) tally.emplace(energy, record.num_paths);
  const std::vector<PathOp>& ops = record.ops;
  for (size_t i = 0; i < ops.size();) {
    const PathOp& op = ops[i++];
    switch (op.kind) {
      case PathOp::kVertex: {
        if (tally) tally->Vertex();
        const BcsdfVertex<T> vertex =
            PrepareBcsdfVertex(params, op.vertex.sin_theta_i, op.vertex.cos_theta_i, op.vertex.h);
        for (; i < ops.size() && (ops[i].kind == PathOp::kConnect ||
                                  ops[i].kind == PathOp::kContinue);
             ++i) {
          const PathOp& out = ops[i];
          const BcsdfValue<T> value = EvaluateBcsdf(vertex, out.direction.sin_theta_o,
                                                    out.direction.cos_theta_o, out.direction.phi);
          if (tally) tally->Direction(out, value);
          if (out.kind == PathOp::kConnect) {
            if (!(out.flags & PathOp::kOccluded)) {
              estimate = estimate + throughput * value.total * out.factor;
            }
          } else {
            throughput = throughput * value.total * out.factor;
          }
        }
        break;
      }
      case PathOp::kConnect:
      case PathOp::kContinue:
        LOG(FATAL) << "path record: a direction without its vertex";
        break;
      case PathOp::kEmit:
        if (tally) tally->Emit(op);
        estimate = estimate + throughput * op.factor;
        break;
      case PathOp::kPathEnd:
        if (tally) tally->StartPath();
        if (path_values) {
          path_values->push_back(estimate - path_start);
          path_start = estimate;
        }
        throughput = T(1.0);
        break;
    }
  }
  return record.num_paths > 0 ? estimate / double(record.num_paths) : estimate;
}

template <typename T>
T ReplayPath(const PathRecord& record, const FurParams<T>& p, const BcsdfConfig& config,
             EffectEnergy* energy = nullptr, std::vector<T>* path_values = nullptr) {
  return ReplayPath(record, PrepareBcsdfParams(p, config), energy, path_values);
}

}  // namespace hairceres
