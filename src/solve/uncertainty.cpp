#include "solve/uncertainty.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <glog/logging.h>

#include "cost/fur_problem.h"
#include "cost/image_metric.h"
#include "cost/jacobian_noise.h"
#include "cost/parameter_block.h"
#include "cost/pixel_residual.h"
#include "solve/interrupt.h"
#include "solve/solve_result.h"

namespace hairceres {
namespace {

using Jet10 = ceres::Jet<double, kNumFurParams>;

// The covariance blocks of y and of each exposure block from `problem`, times
// the residuals' variance; nothing when Ceres cannot compute them.
struct Covariances {
  std::array<double, kNumFurParams * kNumFurParams> params;
  std::vector<double> log_exposure;  // variances, per block
};
std::optional<Covariances> ScaledCovariance(ceres::Problem* problem, double* y, std::vector<double>* log_exposure,
                                            size_t num_free, int threads) {
  double cost = 0.0;
  std::vector<double> residuals;
  ceres::CRSMatrix jacobian;
  // With the Jacobian: ceres::Covariance does not survive a non-finite one.
  if (!problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, &residuals, nullptr, &jacobian)) {
    return std::nullopt;
  }
  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::DENSE_SVD;
  cov_options.null_space_rank = -1;
  cov_options.min_reciprocal_condition_number = 1e-14;
  cov_options.num_threads = threads;
  ceres::Covariance covariance(cov_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{y, y}};
  for (double& v : *log_exposure) blocks.push_back({&v, &v});
  if (!covariance.Compute(blocks, problem)) return std::nullopt;
  Covariances c;
  covariance.GetCovarianceBlock(y, y, c.params.data());
  for (double& v : *log_exposure) {
    double var = 0.0;
    covariance.GetCovarianceBlock(&v, &v, &var);
    c.log_exposure.push_back(var);
  }
  // Ceres assumes unit residual variance; scale by the residuals' own.
  const double dof = std::max(1.0, double(residuals.size()) - double(num_free + log_exposure->size()));
  double rss = 0.0;
  for (double r : residuals) rss += r * r;
  for (double& v : c.params) v *= rss / dof;
  for (double& v : c.log_exposure) v *= rss / dof;
  return c;
}

// J^T J and its noise from each pixel's paths replayed one by one, and each
// pixel's two halves of paths for the Fisher information.
PixelInformation Information(const Experiment& e, const std::vector<PixelRef>& pixels, const PathRecords& records,
                             const FurParams<double>& p, const Exposures& exposure,
                             std::vector<FisherPixel>* halves) {
  std::vector<PixelInformation> per_pixel(pixels.size());
  halves->assign(pixels.size(), FisherPixel());
  FurParams<Jet10> pj;
  for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);
  const BcsdfParams<Jet10> prepared = PrepareBcsdfParams(pj, e.setup.config);
  ParallelForInterruptible(e, pixels.size(), [&](size_t j) {
    std::vector<Jet10> path_values;
    ReplayPath(*records[j], prepared, nullptr, &path_values);
    const double s = exposure[pixels[j].view];  // J = s dI/dx
    per_pixel[j].AddPixel(path_values, s * s * RelativeWeight(pixels[j].level) / double(pixels.size()));
    (*halves)[j] = FisherPixel::FromHalves(pixels[j].view, path_values);
    return true;
  }, "uncertainty interrupted");
  PixelInformation information;
  for (const PixelInformation& one : per_pixel) information.Add(one);
  return information;
}

// Each pixel's target variance: a rendered target's from its paths' spread
// and path count; a given image's (a photo, whose noise is unknown) the mean
// over its view's pixels of the product of the two halves' residuals,
// (t - s I1)(t - s I2), unbiased for the squared error (noise and misfit).
std::vector<double> TargetVariances(const Experiment& e, const std::vector<PixelRef>& pixels,
                                    const std::vector<FisherPixel>& halves, const Exposures& exposure) {
  std::vector<double> residual_sum(e.targets.size(), 0.0), squared_sum(e.targets.size(), 0.0);
  std::vector<int> count(e.targets.size(), 0);
  for (size_t j = 0; j < pixels.size(); ++j) {
    const int v = pixels[j].view;
    const double s = exposure[v], t = pixels[j].target;
    const double cross = (t - s * halves[j].value[0]) * (t - s * halves[j].value[1]);
    if (!std::isfinite(cross)) continue;
    residual_sum[v] += cross;
    squared_sum[v] += std::pow(t - s * 0.5 * (halves[j].value[0] + halves[j].value[1]), 2);
    ++count[v];
  }
  std::vector<double> variance;
  for (size_t j = 0; j < pixels.size(); ++j) {
    const int v = pixels[j].view;
    const double s = exposure[v];
    if (e.target_spp[v] > 0) {
      variance.push_back(s * s * halves[j].path_variance / e.target_spp[v]);
    } else {
      // The cross product can come out negative where the noise is small.
      const double cross = residual_sum[v] / std::max(1, count[v]);
      variance.push_back(cross > 0.0 ? cross : squared_sum[v] / std::max(1, count[v]));
    }
  }
  return variance;
}

// The bound of our loss at the estimate, from the uncertainty's pixels.
FisherBounds BoundsAtEstimate(const Experiment& e, const std::vector<PixelRef>& pixels,
                              const std::vector<FisherPixel>& halves, const Exposures& exposure) {
  std::vector<double> weight;
  for (const PixelRef& px : pixels) weight.push_back(RelativeWeight(px.level));
  const FisherSums sums = SumFisher(e, halves, exposure, TargetVariances(e, pixels, halves, exposure), weight,
                                    double(e.pool.size()) / double(pixels.size()));
  return LossBounds(sums, e.fixed);
}

}  // namespace

Uncertainty EstimateUncertainty(const Experiment& e, const FurParams<double>& p, const Exposures& exposure,
                                int deriv_spp, uint64_t seed, std::vector<std::string>* notes) {
  Uncertainty u;
  u.exposure_sd.resize(exposure.size());
  const PixelSampler sampler(e.pool, PixelSampling::kUniform);
  Rng rng(HashSeed(seed, {0x31}));
  const int count = std::min<int>(2048, int(e.pool.size()) * 4);
  std::vector<PixelRef> pixels;
  for (const SampledPixel& s : sampler.Draw(count, rng)) pixels.push_back(sampler.pixel(s.index));
  VLOG(1) << "uncertainty: tracing " << pixels.size() << " pixels, " << deriv_spp << " paths each";
  const PathRecords records = TracePixels(e, pixels, p, deriv_spp, HashSeed(seed, {0x32}));
  FurParams<double> y = p;
  ExposureBlocks blocks(e, exposure);
  ceres::Problem problem;
  NonFiniteLog non_finite;
  for (size_t j = 0; j < pixels.size(); ++j) {
    const PixelRef& px = pixels[j];
    const double scale = std::sqrt(RelativeWeight(px.level) / double(pixels.size()));
    if (double* log_exposure = blocks.Block(e, px.view)) {
      problem.AddResidualBlock(
          new ExposedPixelResidual(records[j], px.target, 0.0, scale * exposure[px.view], e.setup.config, px,
                                   &non_finite, Interrupted),
          nullptr, y.v.data(), log_exposure);
    } else {
      const double s = exposure[px.view];
      problem.AddResidualBlock(new PixelResidual(records[j], px.target / s, scale * s, e.setup.config, px,
                                                 &non_finite, Interrupted),
                               nullptr, y.v.data());
    }
  }
  ConfigureFurParameterBlock(&problem, y.v.data(), e.fixed);
  const std::vector<int> free = FreeParameters(e.fixed);
  if (free.empty() && blocks.log_value.empty()) return u;
  std::vector<FisherPixel> halves;
  const PixelInformation information = Information(e, pixels, records, p, exposure, &halves);
  const FisherBounds bounds = BoundsAtEstimate(e, pixels, halves, exposure);
  for (int i = 0; i < kNumFurParams; ++i) u.verdict[i] = bounds.verdict[i];
  u.verdict_resolved = bounds.resolved;
  u.bound_percent = bounds.percent;
  VLOG(1) << "uncertainty: covariance of " << pixels.size() << " pixels";
  const auto c = ScaledCovariance(&problem, y.v.data(), &blocks.log_value, free.size(), e.setup.threads);
  // Interrupted, the residuals fail and so does the covariance.
  if (Interrupted()) throw Interruption("uncertainty interrupted");
  if (!c) {
    // A non-finite pixel makes the covariance fail: say which one.
    if (non_finite.count() > 0) AddNote(notes, "uncertainty not computed: " + non_finite.Summary(e.ViewNames()));
    return u;
  }
  const std::array<std::optional<double>, kNumFurParams> widen = JacobianNoiseFactors(information, e.fixed);
  // A resolved "undetermined" verdict leaves the parameter null. An
  // unresolved one is reported beside the covariance, not in its place:
  // where the paths' values are heavy-tailed the cross estimate of the
  // information is too noisy to say (docs/fisher.md). Where the bound
  // exists, no sd is reported below it.
  for (int i : free) {
    const double var = c->params[i * kNumFurParams + i];
    const bool blind = bounds.verdict[i] == Verdict::kUndetermined && bounds.resolved[i];
    if (blind || !(var >= 0.0) || !std::isfinite(var) || !widen[i]) {
      u.undetermined.push_back(std::string(kFurParamNames[i]));
      continue;
    }
    double sd = std::sqrt(var) * *widen[i];
    if (bounds.sd[i]) sd = std::max(sd, *bounds.sd[i]);
    u.sd[i] = sd;
  }
  // An exposure's: s times its log's (not widened by the Jacobians' noise).
  for (size_t v = 0; v < exposure.size(); ++v) {
    const int b = blocks.IndexOf(e, int(v));
    if (b < 0 || !(c->log_exposure[b] >= 0.0) || !std::isfinite(c->log_exposure[b])) continue;
    u.exposure_sd[v] = exposure[v] * std::sqrt(c->log_exposure[b]);
  }
  return u;
}

}  // namespace hairceres
