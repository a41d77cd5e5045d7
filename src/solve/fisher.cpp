#include "solve/fisher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <glog/logging.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cost/image_metric.h"
#include "cost/parameter_block.h"
#include "render/rng.h"
#include "solve/interrupt.h"
#include "solve/progress.h"
#include "solve/stopwatch.h"

namespace hairceres {
namespace {

using Jet10 = ceres::Jet<double, kNumFurParams>;
using json = nlohmann::json;

// Seeds of the two path sets and of the pixel draw (streams of their own).
constexpr uint64_t kSetA = 0xa, kSetB = 0xb, kDraw = 0x51;

// Welford over the contributions of paths [begin, end): mean and sum of
// squared deviations; and the sums of each path group.
struct PathMoments {
  int n = 0;
  double mean = 0.0, m2 = 0.0;
  std::array<FisherPixel::GroupSum, kFisherGroups> groups{};
};
PathMoments MomentsOf(const std::vector<Jet10>& paths, size_t begin, size_t end) {
  PathMoments m;
  for (size_t k = begin; k < end; ++k) {
    ++m.n;
    const double delta = paths[k].a - m.mean;
    m.mean += delta / m.n;
    m.m2 += delta * (paths[k].a - m.mean);
    FisherPixel::GroupSum& g = m.groups[(k - begin) % kFisherGroups];
    ++g.n;
    g.value += paths[k].a;
    g.jacobian += paths[k].v;
  }
  return m;
}

FisherPixel FromMoments(int view, const PathMoments& a, const PathMoments& b) {
  FisherPixel px;
  px.view = view;
  px.value = {a.mean, b.mean};
  px.groups = {a.groups, b.groups};
  const int dof = std::max(0, a.n - 1) + std::max(0, b.n - 1);
  px.path_variance = dof > 0 ? (a.m2 + b.m2) / dof : 0.0;
  return px;
}

// The symmetric m x m block of `m` over `rows`.
Eigen::MatrixXd Block(const Eigen::MatrixXd& m, const std::vector<int>& rows) {
  Eigen::MatrixXd b(rows.size(), rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    for (size_t c = 0; c < rows.size(); ++c) b(r, c) = 0.5 * (m(rows[r], rows[c]) + m(rows[c], rows[r]));
  }
  return b;
}

// Eigenvalues at most this carry no usable information.
double EigenFloor(const Eigen::VectorXd& values) { return kRelativeEigenFloor * std::max(values.maxCoeff(), 0.0); }

// The nearest positive semi-definite matrix (negative eigenvalues set to 0),
// and whether any eigenvalue was at most the floor: a direction of no
// usable information.
Eigen::MatrixXd PositivePart(const Eigen::MatrixXd& m, bool* blind) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(m);
  const Eigen::VectorXd& values = eigen.eigenvalues();
  const double floor = EigenFloor(values);
  if (blind) *blind = !(values.minCoeff() > floor);
  return eigen.eigenvectors() * values.cwiseMax(0.0).asDiagonal() * eigen.eigenvectors().transpose();
}

// The pseudo-inverse of a symmetric matrix over its eigenvalues above the
// floor, and per row its share in the directions dropped.
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& h, Eigen::VectorXd* dropped_share) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(h);
  const Eigen::VectorXd& values = eigen.eigenvalues();
  const double floor = EigenFloor(values);
  Eigen::MatrixXd inverse = Eigen::MatrixXd::Zero(h.rows(), h.cols());
  *dropped_share = Eigen::VectorXd::Zero(h.rows());
  for (int k = 0; k < values.size(); ++k) {
    const Eigen::VectorXd v = eigen.eigenvectors().col(k);
    if (values(k) > floor && floor > 0.0) {
      inverse += v * v.transpose() / values(k);
    } else {
      *dropped_share += v.cwiseAbs2();
    }
  }
  return inverse;
}

// The sandwich's covariance C = H^+ M H^+ with the prior P (prior_information
// on the first n rows, kExposurePriorInformation on the rest) combined as
// information, (C^-1 + P)^-1, by Woodbury without inverting C: with Q H's
// eigenvectors above the floor and C_Q = L^-1 Q^T M Q L^-1 (L their
// eigenvalues), it is P^-1 - P^-1 Q (C_Q + Q^T P^-1 Q)^-1 Q^T P^-1. A blind
// direction of H (outside Q) keeps the prior's variance. One where C has
// none (M clipped to 0: no gradient noise) keeps none; the jackknife shows
// whether that is noise.
Eigen::MatrixXd WithPrior(const Eigen::MatrixXd& h, const Eigen::MatrixXd& m, int n, double prior_information) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(h);
  const Eigen::VectorXd& values = eigen.eigenvalues();
  const double floor = EigenFloor(values);
  std::vector<int> kept;
  for (int k = 0; k < values.size(); ++k) {
    if (values(k) > floor && floor > 0.0) kept.push_back(k);
  }
  Eigen::VectorXd prior_variance = Eigen::VectorXd::Constant(h.rows(), 1.0 / kExposurePriorInformation);
  prior_variance.head(n).setConstant(1.0 / prior_information);
  if (kept.empty()) return prior_variance.asDiagonal();
  Eigen::MatrixXd q(h.rows(), kept.size());
  Eigen::VectorXd inverse_values(kept.size());
  for (size_t c = 0; c < kept.size(); ++c) {
    q.col(c) = eigen.eigenvectors().col(kept[c]);
    inverse_values(c) = 1.0 / values(kept[c]);
  }
  const Eigen::MatrixXd c_q = inverse_values.asDiagonal() * (q.transpose() * m * q) * inverse_values.asDiagonal();
  const Eigen::MatrixXd p_q = prior_variance.asDiagonal() * q;  // P^-1 Q
  const Eigen::MatrixXd k = c_q + q.transpose() * p_q;
  return Eigen::MatrixXd(prior_variance.asDiagonal()) - p_q * k.ldlt().solve(p_q.transpose());
}

// The eigen-directions of the parameters' marginal covariance (range units),
// as informations, weakest first. A direction of (numerically) zero variance
// is one the pseudo-inverse dropped: no information.
std::vector<FisherDirection> Directions(const Eigen::MatrixXd& covariance, const std::vector<int>& free,
                                        bool* singular) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
  const Eigen::VectorXd& values = eigen.eigenvalues();
  const double tiny = 1e-14 * std::max(values.cwiseAbs().maxCoeff(), 0.0);
  std::vector<FisherDirection> out;
  for (int k = 0; k < values.size(); ++k) {
    FisherDirection d;
    for (size_t r = 0; r < free.size(); ++r) d.vector[free[r]] = eigen.eigenvectors()(r, k);
    if (values(k) > tiny && tiny > 0.0) {
      d.value = 1.0 / values(k);
      d.bound_percent = 100.0 * std::sqrt(values(k));
    } else {
      *singular = true;
    }
    out.push_back(d);
  }
  std::sort(out.begin(), out.end(), [](const FisherDirection& a, const FisherDirection& b) {
    if (!a.bound_percent || !b.bound_percent) return !a.bound_percent && b.bound_percent;
    return *a.bound_percent > *b.bound_percent;
  });
  return out;
}

json DirectionJson(const FisherDirection& d) {
  json v = json::object();
  for (int i = 0; i < kNumFurParams; ++i) v[std::string(kFurParamNames[i])] = d.vector[i];
  return {{"value", d.value}, {"bound_percent_of_range", d.bound_percent ? json(*d.bound_percent) : json(nullptr)},
          {"vector", v}};
}

std::vector<std::string> NamesOf(const std::vector<int>& indices) {
  std::vector<std::string> names;
  for (int i : indices) names.push_back(std::string(kFurParamNames[i]));
  return names;
}

std::string Cell(const std::optional<double>& v, const char* format) {
  if (!v) return "none";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, *v);
  return buf;
}

// Each pixel's two path sets at p, traced a chunk at a time.
std::vector<FisherPixel> TraceFisherPixels(const Experiment& e, const std::vector<PixelRef>& pixels,
                                           const FurParams<double>& p, const FisherOptions& o) {
  FurParams<Jet10> pj;
  for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);
  const BcsdfParams<Jet10> prepared = PrepareBcsdfParams(pj, e.setup.config);
  std::function<void(double)> progress;
  if (o.progress) {
    progress = PercentProgress("fisher (" + std::to_string(pixels.size()) + " pixels x 2 x " +
                               std::to_string(o.spp) + " paths)", 10);
  }
  std::vector<FisherPixel> out(pixels.size());
  tbb::task_arena arena(e.setup.threads);
  for (size_t begin = 0; begin < pixels.size(); begin += kFisherChunk) {
    if (Interrupted()) {
      if (o.progress) std::fprintf(stderr, "\nfisher: interrupted\n");
      throw Interruption("fisher interrupted");
    }
    const std::vector<PixelRef> chunk(pixels.begin() + begin, pixels.begin() + std::min(pixels.size(), begin + kFisherChunk));
    const PathRecords a = TracePixels(e, chunk, p, o.spp, HashSeed(o.seed, {kSetA, begin}));
    const PathRecords b = TracePixels(e, chunk, p, o.spp, HashSeed(o.seed, {kSetB, begin}));
    arena.execute([&] {
      tbb::parallel_for(size_t(0), chunk.size(), [&](size_t k) {
        std::vector<Jet10> va, vb;
        ReplayPath(*a[k], prepared, nullptr, &va);
        ReplayPath(*b[k], prepared, nullptr, &vb);
        out[begin + k] = FisherPixel::FromSets(chunk[k].view, va, vb);
      });
    });
    if (progress) progress(double(begin + chunk.size()) / double(pixels.size()));
  }
  if (o.progress) std::fprintf(stderr, "\n");
  return out;
}

}  // namespace

std::string_view VerdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kDetermined: return "determined";
    case Verdict::kWeak: return "weak";
    case Verdict::kUndetermined: return "undetermined";
    case Verdict::kFixed: return "fixed";
  }
  return "undetermined";
}

std::optional<Verdict> VerdictFromName(std::string_view name) {
  for (Verdict v : {Verdict::kDetermined, Verdict::kWeak, Verdict::kUndetermined, Verdict::kFixed}) {
    if (VerdictName(v) == name) return v;
  }
  return std::nullopt;
}

Verdict VerdictOf(std::optional<double> bound_percent) {
  if (!bound_percent || !std::isfinite(*bound_percent)) return Verdict::kUndetermined;
  if (*bound_percent <= kDeterminedPercent) return Verdict::kDetermined;
  if (*bound_percent <= kWeakPercent) return Verdict::kWeak;
  return Verdict::kUndetermined;
}

FisherBounds SandwichBounds(const Eigen::MatrixXd& curvature, const Eigen::MatrixXd& spread,
                            const std::vector<int>& fixed, double prior_information) {
  CHECK_GE(curvature.rows(), kNumFurParams);
  CHECK(curvature.rows() == curvature.cols() && spread.rows() == curvature.rows() && spread.cols() == curvature.cols());
  CHECK_GE(prior_information, 0.0);
  FisherBounds b;
  b.verdict.fill(Verdict::kFixed);
  const std::vector<int> free = FreeParameters(fixed);
  const int exposures = int(curvature.rows()) - kNumFurParams;
  b.log_exposure_sd.resize(exposures);
  std::vector<int> rows = free;
  for (int g = 0; g < exposures; ++g) rows.push_back(kNumFurParams + g);
  for (int i : free) b.verdict[i] = Verdict::kUndetermined;
  if (rows.empty()) return b;
  if (!curvature.allFinite() || !spread.allFinite()) {
    b.singular = true;
    return b;
  }
  const Eigen::MatrixXd h = PositivePart(Block(curvature, rows), &b.singular);
  const Eigen::MatrixXd m = PositivePart(Block(spread, rows), nullptr);
  const int n = int(free.size());
  Eigen::VectorXd dropped;
  Eigen::MatrixXd covariance;
  if (prior_information > 0.0) {
    covariance = WithPrior(h, m, n, prior_information);
    dropped = Eigen::VectorXd::Zero(rows.size());
  } else {
    const Eigen::MatrixXd inverse = PseudoInverse(h, &dropped);
    covariance = inverse * m * inverse;
  }
  for (size_t r = 0; r < rows.size(); ++r) {
    if (dropped(r) > kUndeterminedShare || !(covariance(r, r) > 0.0)) continue;
    const double sd = std::sqrt(covariance(r, r));
    if (rows[r] >= kNumFurParams) {
      b.log_exposure_sd[rows[r] - kNumFurParams] = sd;
      continue;
    }
    const int i = rows[r];
    b.percent[i] = 100.0 * sd;
    b.sd[i] = sd * kFurParamBounds[i].range();
    b.verdict[i] = VerdictOf(b.percent[i]);
  }
  if (!free.empty()) b.eigen = Directions(covariance.topLeftCorner(n, n), free, &b.singular);
  return b;
}

FisherBounds JackknifedBounds(const Eigen::MatrixXd& curvature, const Eigen::MatrixXd& spread,
                              const std::vector<Eigen::MatrixXd>& curvature_without,
                              const std::vector<Eigen::MatrixXd>& spread_without, const std::vector<int>& fixed) {
  CHECK_EQ(curvature_without.size(), spread_without.size());
  FisherBounds b = SandwichBounds(curvature, spread, fixed);
  const size_t k = curvature_without.size();
  if (k < 2) return b;
  const double scale = double(k) / double(k - 1);
  std::array<std::vector<double>, kNumFurParams> replicates;
  std::array<bool, kNumFurParams> lost{};
  for (size_t batch = 0; batch < k; ++batch) {
    const FisherBounds without = SandwichBounds(curvature_without[batch], spread_without[batch], fixed);
    for (int i = 0; i < kNumFurParams; ++i) {
      if (without.percent[i]) {
        replicates[i].push_back(*without.percent[i]);
      } else {
        lost[i] = true;
      }
    }
  }
  for (int i = 0; i < kNumFurParams; ++i) {
    if (!b.percent[i] || lost[i]) continue;
    double mean = 0.0, squares = 0.0;
    for (double r : replicates[i]) mean += r / double(k);
    for (double r : replicates[i]) squares += (r - mean) * (r - mean);
    b.percent_sd[i] = std::sqrt(squares / scale);
    b.resolved[i] = *b.percent_sd[i] <= kResolvedRelativeSd * *b.percent[i];
  }
  return b;
}

FisherBounds LossBounds(const FisherSums& s, const std::vector<int>& fixed) {
  return JackknifedBounds(s.curvature, s.spread, s.curvature_without, s.spread_without, fixed);
}

FisherBounds EfficientBounds(const FisherSums& s, const std::vector<int>& fixed) {
  return JackknifedBounds(s.efficient, s.efficient, s.efficient_without, s.efficient_without, fixed);
}

FisherPixel FisherPixel::FromSets(int view, const std::vector<Jet10>& a, const std::vector<Jet10>& b) {
  return FromMoments(view, MomentsOf(a, 0, a.size()), MomentsOf(b, 0, b.size()));
}

FisherPixel FisherPixel::FromHalves(int view, const std::vector<Jet10>& paths) {
  const size_t half = paths.size() / 2;
  return FromMoments(view, MomentsOf(paths, 0, half), MomentsOf(paths, half, paths.size()));
}

namespace {

// A pixel's path groups in range units (z_g, n_g over both sets) and their
// totals, from which each left-out group's product costs O(rows^2).
struct GroupTotals {
  std::array<Eigen::VectorXd, 2 * kFisherGroups> z;
  std::array<double, 2 * kFisherGroups> n{};
  Eigen::VectorXd sum;
  Eigen::MatrixXd squares;
  double count = 0.0, count_squares = 0.0;

  GroupTotals(const FisherPixel& px, double scale, int exposure_row, int rows)
      : sum(Eigen::VectorXd::Zero(rows)), squares(Eigen::MatrixXd::Zero(rows, rows)) {
    for (int set = 0; set < 2; ++set) {
      for (int g = 0; g < kFisherGroups; ++g) {
        const FisherPixel::GroupSum& group = px.groups[set][g];
        Eigen::VectorXd& v = z[set * kFisherGroups + g];
        v = Eigen::VectorXd::Zero(rows);
        for (int i = 0; i < kNumFurParams; ++i) v(i) = scale * group.jacobian(i) * kFurParamBounds[i].range();
        if (exposure_row >= 0) v(exposure_row) = scale * group.value;
        n[set * kFisherGroups + g] = group.n;
        sum += v;
        squares += v * v.transpose();
        count += group.n;
        count_squares += double(group.n) * group.n;
      }
    }
  }

  Eigen::MatrixXd Outer(int without) const {
    Eigen::VectorXd s = sum;
    Eigen::MatrixXd q = squares;
    double c = count, c2 = count_squares;
    if (without >= 0) {
      for (int k : {without, kFisherGroups + without}) {
        s -= z[k];
        q -= z[k] * z[k].transpose();
        c -= n[k];
        c2 -= n[k] * n[k];
      }
    }
    const double pairs = c * c - c2;
    if (!(pairs > 0.0)) return Eigen::MatrixXd::Constant(q.rows(), q.cols(), std::numeric_limits<double>::quiet_NaN());
    return (s * s.transpose() - q) / pairs;
  }
};

// Adds pixel j's terms to H, M and F: `cross` its E[g] E[g]^T.
void AddPixelTerm(const Eigen::MatrixXd& cross, double weight, double target_variance, double sampling_weight,
                  double variance_floor, Eigen::MatrixXd* curvature, Eigen::MatrixXd* spread,
                  Eigen::MatrixXd* efficient, int* floored) {
  const double w = weight * sampling_weight;
  *curvature += w * cross;
  *spread += (w * weight * target_variance) * cross;
  const double v = std::max(target_variance, variance_floor);
  if (floored && v > target_variance) ++*floored;
  if (v > 0.0) *efficient += (sampling_weight / v) * cross;
}

}  // namespace

Eigen::MatrixXd UnbiasedMeanOuter(const FisherPixel& px, int without, double scale, int exposure_row, int n) {
  return GroupTotals(px, scale, exposure_row, n).Outer(without);
}

FisherSums SumFisher(const Experiment& e, const std::vector<FisherPixel>& pixels, const Exposures& exposure,
                     const std::vector<double>& target_variance, const std::vector<double>& metric_weight,
                     double sampling_weight) {
  CHECK_EQ(pixels.size(), target_variance.size());
  CHECK_EQ(pixels.size(), metric_weight.size());
  const ExposureBlocks blocks(e, exposure);
  const int n = kNumFurParams + int(blocks.log_value.size());
  FisherSums s;
  s.curvature = s.spread = s.efficient = Eigen::MatrixXd::Zero(n, n);
  // The floor keeps a pixel with (next to) no noise from dominating F.
  std::vector<double> positive;
  for (double v : target_variance) {
    if (v > 0.0 && std::isfinite(v)) positive.push_back(v);
  }
  if (!positive.empty()) {
    std::nth_element(positive.begin(), positive.begin() + positive.size() / 2, positive.end());
    s.variance_floor = kVarianceFloorFraction * positive[positive.size() / 2];
  }
  s.curvature_without = s.spread_without = s.efficient_without =
      std::vector<Eigen::MatrixXd>(kFisherGroups, Eigen::MatrixXd::Zero(n, n));
  for (size_t j = 0; j < pixels.size(); ++j) {
    if (!std::isfinite(target_variance[j])) continue;
    const int b = blocks.IndexOf(e, pixels[j].view);
    const GroupTotals totals(pixels[j], exposure[pixels[j].view], b >= 0 ? kNumFurParams + b : -1, n);
    const Eigen::MatrixXd cross = totals.Outer(-1);
    if (!cross.allFinite()) continue;
    AddPixelTerm(cross, metric_weight[j], target_variance[j], sampling_weight, s.variance_floor, &s.curvature,
                 &s.spread, &s.efficient, &s.floored);
    for (int group = 0; group < kFisherGroups; ++group) {
      const Eigen::MatrixXd without = totals.Outer(group);
      if (!without.allFinite()) continue;
      AddPixelTerm(without, metric_weight[j], target_variance[j], sampling_weight, s.variance_floor,
                   &s.curvature_without[group], &s.spread_without[group], &s.efficient_without[group], nullptr);
    }
  }
  return s;
}

FisherResult ComputeFisher(const Experiment& e, const FurParams<double>& p, const Exposures& exposure,
                           const FisherOptions& o) {
  CHECK_GE(o.spp, 2) << "fisher: at least 2 paths per set";
  CHECK_GE(o.target_spp, 1);
  const Stopwatch clock;
  FisherResult r;
  r.options = o;
  r.params = p;
  r.exposure = exposure;
  r.pool = int(e.pool.size());
  std::vector<PixelRef> pixels;
  double sampling_weight = 1.0;
  if (o.pixels <= 0) {
    pixels = e.pool;
  } else {
    const PixelSampler sampler(e.pool, PixelSampling::kUniform);
    Rng rng(HashSeed(o.seed, {kDraw}));
    for (const SampledPixel& s : sampler.Draw(o.pixels, rng)) pixels.push_back(sampler.pixel(s.index));
    sampling_weight = double(e.pool.size()) / double(pixels.size());
  }
  r.pixels = int(pixels.size());
  const std::vector<FisherPixel> stats = TraceFisherPixels(e, pixels, p, o);
  std::vector<double> variance, weight;
  for (const FisherPixel& px : stats) {
    const double s = exposure[px.view];
    variance.push_back(s * s * px.path_variance / o.target_spp);
    // The target's expected level, as the cost's 3x3 mean estimates it.
    weight.push_back(RelativeWeight(s * 0.5 * (px.value[0] + px.value[1])));
  }
  r.sums = SumFisher(e, stats, exposure, variance, weight, sampling_weight);
  r.bounds = LossBounds(r.sums, e.fixed);
  r.cramer_rao = EfficientBounds(r.sums, e.fixed);
  r.seconds = clock.Seconds();
  return r;
}

json NamedJson(const std::array<std::optional<double>, kNumFurParams>& values) {
  json j = json::object();
  for (int i = 0; i < kNumFurParams; ++i) {
    j[std::string(kFurParamNames[i])] = values[i] && std::isfinite(*values[i]) ? json(*values[i]) : json(nullptr);
  }
  return j;
}

json VerdictJson(const std::array<Verdict, kNumFurParams>& verdict) {
  json j = json::object();
  for (int i = 0; i < kNumFurParams; ++i) j[std::string(kFurParamNames[i])] = std::string(VerdictName(verdict[i]));
  return j;
}

json BoundsJson(const FisherBounds& b, const Experiment& e, const Exposures& exposure) {
  json j;
  j["bound"] = NamedJson(b.sd);
  j["bound_percent_of_range"] = NamedJson(b.percent);
  j["bound_sd_percent"] = NamedJson(b.percent_sd);
  j["resolved"] = json::object();
  for (int i = 0; i < kNumFurParams; ++i) j["resolved"][std::string(kFurParamNames[i])] = b.resolved[i];
  j["verdict"] = VerdictJson(b.verdict);
  j["eigen"] = json::array();
  for (const FisherDirection& d : b.eigen) j["eigen"].push_back(DirectionJson(d));
  if (e.FitsExposure()) {
    const ExposureBlocks blocks(e, exposure);
    j["exposure_bound"] = json::object();
    for (size_t v = 0; v < exposure.size(); ++v) {
      const int g = blocks.IndexOf(e, int(v));
      if (g < 0) continue;
      const auto& sd = b.log_exposure_sd[g];
      j["exposure_bound"][e.setup.scene.views[v].name] = sd ? json(exposure[v] * *sd) : json(nullptr);
    }
  }
  return j;
}

json FisherToJson(const FisherResult& r, const Experiment& e) {
  json j;
  j["scene"] = e.setup.scene.path;
  j["params"] = FurParamsToJson(r.params);
  j["target_spp"] = r.options.target_spp;
  j["spp"] = r.options.spp;
  j["box_prior_information"] = kBoxPriorInformation;
  j["seed"] = r.options.seed;
  j["effects"] = e.setup.effects.Summary();
  j["free"] = NamesOf(FreeParameters(e.fixed));
  std::vector<int> user_fixed;
  for (int i : e.fixed) {
    if (!IsFixed(e.frozen_by_effects, i)) user_fixed.push_back(i);
  }
  j["fixed"] = NamesOf(user_fixed);
  j["frozen_by_effects"] = NamesOf(e.frozen_by_effects);
  j.update(BoundsJson(r.bounds, e, r.exposure));
  j["singular"] = r.bounds.singular;
  j["cramer_rao"] = BoundsJson(r.cramer_rao, e, r.exposure);
  j["pixels"] = {{"used", r.pixels}, {"covered", r.pool}, {"floored", r.sums.floored},
                 {"variance_floor", r.sums.variance_floor}};
  json matrix = json::array();
  for (int a = 0; a < r.sums.curvature.rows(); ++a) {
    json row = json::array();
    for (int c = 0; c < r.sums.curvature.cols(); ++c) {
      row.push_back(std::isfinite(r.sums.curvature(a, c)) ? json(r.sums.curvature(a, c)) : json(nullptr));
    }
    matrix.push_back(row);
  }
  j["curvature"] = matrix;
  j["seconds"] = r.seconds;
  return j;
}

std::string FisherTable(const FisherResult& r) {
  std::ostringstream s;
  char line[200];
  std::snprintf(line, sizeof line, "%-10s %12s %10s %9s %14s  %s\n", "parameter", "bound (sd)", "% range", "its sd",
                "Cramer-Rao %", "verdict");
  s << line;
  for (int i = 0; i < kNumFurParams; ++i) {
    const bool fixed = r.bounds.verdict[i] == Verdict::kFixed;
    const std::string verdict(VerdictName(r.bounds.verdict[i]));
    std::snprintf(line, sizeof line, "%-10s %12s %10s %9s %14s  %s\n", std::string(kFurParamNames[i]).c_str(),
                  fixed ? "-" : Cell(r.bounds.sd[i], "%.4g").c_str(), fixed ? "-" : Cell(r.bounds.percent[i], "%.3g").c_str(),
                  fixed ? "-" : Cell(r.bounds.percent_sd[i], "%.2g").c_str(),
                  fixed ? "-" : Cell(r.cramer_rao.percent[i], "%.3g").c_str(),
                  (fixed || r.bounds.resolved[i] ? verdict : verdict + " (unresolved: raise --spp)").c_str());
    s << line;
  }
  if (!r.bounds.eigen.empty()) {
    const FisherDirection& weakest = r.bounds.eigen.front();
    s << "weakest direction (bound " << Cell(weakest.bound_percent, "%.3g") << "% along it):";
    for (int i = 0; i < kNumFurParams; ++i) {
      if (std::abs(weakest.vector[i]) >= 0.1) s << " " << kFurParamNames[i] << " " << Cell(weakest.vector[i], "%.2f");
    }
    s << "\n";
  }
  if (r.bounds.singular) {
    s << "singular: some directions carry no usable information (the box bounds them: "
      << Cell(100.0 / std::sqrt(kBoxPriorInformation), "%.3g") << "% of the range)\n";
  }
  return s.str();
}

}  // namespace hairceres
