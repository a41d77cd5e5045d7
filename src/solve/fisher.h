// The Fisher information of a scene's images at given parameters, and the
// bound it puts on an estimate from a target whose pixel j is the mean of N
// paths: t_j = s I_j(p) + noise of variance v_j = s^2 Var(one path) / N (s
// the view's exposure), the pixels independent.
//
// Two bounds (docs/fisher.md). Our loss sum_j w_j (t_j - s I_j)^2, w_j the
// metric's weight (cost/image_metric.h), has the curvature H = sum_j w_j X_j
// and its gradient the covariance M = sum_j w_j^2 v_j X_j under the target's
// noise, X_j = E[g_j] E[g_j]^T, g_j the pixel's derivative; its minimiser
// scatters with H^-1 M H^-1 (the sandwich): "bound", what an estimator of our
// loss can reach at best. With w_j = 1 / v_j it is the Cramér–Rao bound F^-1,
// F = sum_j X_j / v_j, of any unbiased estimate: "cramer_rao".
//
// E[g] E[g]^T comes without the replayed Jacobians' noise from products of
// independent paths only: the pixel's paths (two sets) fall into 2K groups
// and the products of distinct groups' sums are unbiased for it, while
// g g^T overstates it by g's own covariance (cost/jacobian_noise.h). A
// fitted exposure is a nuisance parameter: its log is an extra row
// (d(s I)/d log s = s I), and the parameters' bounds are those of the full
// inverse, with the exposures marginalised out.
// Everything is in units of each parameter's bound range.
//
// Two safeguards against the cross estimator's noise (docs/fisher.md): the
// box enters as prior information (the van Trees bound), so a direction the
// images do not inform is bounded by the box's own spread instead of being
// infinite and leaking, through the noise of its eigenvector, into every
// parameter; and a jackknife over groups of paths (path k of every pixel's
// sets in group k % K) gives each bound its own sd from the paths' noise, so
// a bound too noisy to place is said to be unresolved.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <ceres/jet.h>
#include <nlohmann/json.hpp>

#include "solve/experiment.h"

namespace hairceres {

// What the bound says of a parameter: determined (at most 2% of its range),
// weak (2-10%), undetermined (more than 10%, or no bound: a direction of no
// information), fixed (not estimated: --fix or frozen by the effects).
enum class Verdict { kDetermined, kWeak, kUndetermined, kFixed };
inline constexpr double kDeterminedPercent = 2.0;
inline constexpr double kWeakPercent = 10.0;
std::string_view VerdictName(Verdict verdict);  // "determined", "weak", "undetermined", "fixed"
std::optional<Verdict> VerdictFromName(std::string_view name);
// A free parameter's verdict from its bound in % of its range (null: none).
Verdict VerdictOf(std::optional<double> bound_percent);

// Eigen-directions of H at most this fraction of its largest eigenvalue (or
// negative: the cross estimator's noise) carry no usable information; a
// parameter with a share above kUndeterminedShare of its unit vector in them
// has no bound.
inline constexpr double kRelativeEigenFloor = 1e-10;
inline constexpr double kUndeterminedShare = 1e-4;

// A parameter uniform over its range has variance range^2 / 12: the box's
// information, 12 per squared range, caps every bound at 100 / sqrt(12) =
// 28.9% of the range. An exposure, unbounded, gets a prior of sd 10 in its
// log (a factor e^10): too weak to matter where the images inform it.
inline constexpr double kBoxPriorInformation = 12.0;
inline constexpr double kExposurePriorInformation = 0.01;
// Path groups of the jackknife.
inline constexpr int kFisherGroups = 16;
// A bound is resolved when its jackknife sd is at most this share of it.
inline constexpr double kResolvedRelativeSd = 0.25;

struct FisherDirection {
  double value = 0.0;                          // information along it, 1 / range^2 (0: none)
  std::array<double, kNumFurParams> vector{};  // unit, zero on fixed parameters
  std::optional<double> bound_percent;         // one sd along it, % of the ranges; null: none
};

struct FisherBounds {
  std::array<std::optional<double>, kNumFurParams> percent;  // sd in % of the range; null: fixed or none
  std::array<std::optional<double>, kNumFurParams> sd;       // the same in the parameter's unit
  std::array<Verdict, kNumFurParams> verdict{};
  // The bound's own sd (jackknife over path groups, % of the range; null:
  // not computed or some group's deletion left no bound), and whether it is resolved:
  // its sd at most kResolvedRelativeSd of it, so the verdict can be trusted.
  std::array<std::optional<double>, kNumFurParams> percent_sd;
  std::array<bool, kNumFurParams> resolved{};
  std::vector<std::optional<double>> log_exposure_sd;        // per fitted group
  std::vector<FisherDirection> eigen;  // the parameters' marginal information, weakest first
  bool singular = false;               // some direction of H carries no usable information
};

// The bounds of the sandwich over the free parameters and the exposure rows
// (rows 10 and on). H and M are first projected onto the positive
// semi-definite matrices (a negative eigenvalue is the cross estimator's
// noise); the sandwich C = H^+ M H^+ is then combined with the prior P as
// information, (C^-1 + P)^-1 (prior_information per squared range on the
// free parameters, kExposurePriorInformation on the exposures), so no bound
// exceeds the prior's. spread = curvature = F gives the van Trees bound
// (F + P)^-1. With a prior of 0: the plain sandwich and Cramér–Rao bounds,
// the pseudo-inverse over H's eigenvalues above the floor.
FisherBounds SandwichBounds(const Eigen::MatrixXd& curvature, const Eigen::MatrixXd& spread,
                            const std::vector<int>& fixed, double prior_information = kBoxPriorInformation);

// One pixel seen through two independent path sets.
struct FisherPixel {
  using Vector = Eigen::Matrix<double, kNumFurParams, 1>;
  int view = 0;
  std::array<double, 2> value{};  // I of each set
  double path_variance = 0.0;     // one path's value, pooled about each set's mean
  // Per set, the sums of value and dI/dp over each path group (path k in
  // group k % K): what the information is made of.
  struct GroupSum {
    int n = 0;
    double value = 0.0;
    Vector jacobian = Vector::Zero();
  };
  std::array<std::array<GroupSum, kFisherGroups>, 2> groups{};

  // From each set's path contributions (ReplayPath's path_values).
  static FisherPixel FromSets(int view, const std::vector<ceres::Jet<double, kNumFurParams>>& a,
                              const std::vector<ceres::Jet<double, kNumFurParams>>& b);
  // One set of independent paths split into its two halves.
  static FisherPixel FromHalves(int view, const std::vector<ceres::Jet<double, kNumFurParams>>& paths);
};

// A pixel's E[g] E[g]^T without bias, g = scale dI/dp in range units (and
// scale I in row exposure_row, -1: none; `rows` rows): the products of
// distinct path groups' sums over both sets, (S S^T - sum_g s_g s_g^T) /
// (N^2 - sum_g n_g^2), group `without` of both sets left out (-1: none).
// Every pair of groups counts, not only pairs across the sets: that halves
// the noise of the product of two errors. NaN without two paths.
Eigen::MatrixXd UnbiasedMeanOuter(const FisherPixel& px, int without, double scale, int exposure_row, int rows);

// H, M and F over the ten parameters and one row per fitted exposure group.
struct FisherSums {
  Eigen::MatrixXd curvature, spread, efficient;
  // The same sums with path group b left out of every pixel (the jackknife's).
  std::vector<Eigen::MatrixXd> curvature_without, spread_without, efficient_without;
  int floored = 0;              // pixels whose target variance was raised to the floor in F
  double variance_floor = 0.0;  // kVarianceFloorFraction of the median positive target variance
};
inline constexpr double kVarianceFloorFraction = 1e-4;

// Sums the pixels: target_variance[j] is v_j, metric_weight[j] w_j; every
// pixel's term is multiplied by sampling_weight (pool / drawn pixels).
FisherSums SumFisher(const Experiment& e, const std::vector<FisherPixel>& pixels, const Exposures& exposure,
                     const std::vector<double>& target_variance, const std::vector<double>& metric_weight,
                     double sampling_weight);

// SandwichBounds of the sums, with each bound's delete-one-group jackknife sd
// over the replicates (the sums without one path group) and its resolution.
FisherBounds JackknifedBounds(const Eigen::MatrixXd& curvature, const Eigen::MatrixXd& spread,
                              const std::vector<Eigen::MatrixXd>& curvature_without,
                              const std::vector<Eigen::MatrixXd>& spread_without, const std::vector<int>& fixed);
// The sandwich ("bound") and the Cramér–Rao ("cramer_rao") bounds of the sums.
FisherBounds LossBounds(const FisherSums& sums, const std::vector<int>& fixed);
FisherBounds EfficientBounds(const FisherSums& sums, const std::vector<int>& fixed);

// Pixels traced (two path sets each) before their values are reduced: the
// records of one chunk are all that is held at once.
constexpr size_t kFisherChunk = 256;

struct FisherOptions {
  int spp = 1024;         // paths per pixel in each of the two sets (at least 2)
  int target_spp = 8192;  // paths per pixel of the target whose noise bounds the estimate
  int pixels = 0;         // 0: every covered pixel that counts; else this many drawn uniformly
  uint64_t seed = 0xf15;
  bool progress = true;   // a percentage on stderr
};

struct FisherResult {
  FisherOptions options;
  FurParams<double> params;
  Exposures exposure;
  FisherSums sums;
  FisherBounds bounds;      // of our loss (the sandwich)
  FisherBounds cramer_rao;  // of any unbiased estimate
  int pixels = 0, pool = 0;
  double seconds = 0.0;
};

// Traces 2 x spp paths per pixel at p (its own seeds), replays them in Jets,
// and bounds what a target of target_spp paths rendered at p (scaled by
// `exposure`) tells. The metric's weight takes the target's level from the
// pixel's mean over both sets. Throws Interruption on Ctrl-C.
FisherResult ComputeFisher(const Experiment& e, const FurParams<double>& p, const Exposures& exposure,
                           const FisherOptions& options);

// {ten names: value or null}.
nlohmann::json NamedJson(const std::array<std::optional<double>, kNumFurParams>& values);
nlohmann::json VerdictJson(const std::array<Verdict, kNumFurParams>& verdict);
// "bound", "bound_percent_of_range", "bound_sd_percent", "resolved",
// "verdict", "eigen" and, with fitted
// exposures, "exposure_bound" ({view: sd of the exposure}).
nlohmann::json BoundsJson(const FisherBounds& bounds, const Experiment& e, const Exposures& exposure);
// The result as `hairceres fisher` writes it (docs/schemas.md).
nlohmann::json FisherToJson(const FisherResult& result, const Experiment& e);
// A table of the bounds for the terminal.
std::string FisherTable(const FisherResult& result);

}  // namespace hairceres
