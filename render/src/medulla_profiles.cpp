#include "render/medulla_profiles.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "render/medulla_walk.h"

namespace hairceres {
namespace {

constexpr char kMagic[8] = {'H', 'C', 'M', 'E', 'D', 'U', 'L', 'A'};
// Bump when the file layout, the meaning of the tables or the simulation
// changes (the file name hashes it with the settings and range).
constexpr uint32_t kCacheFormatVersion = 4;
constexpr uint64_t kTableCN = 0;
constexpr uint64_t kTableCM = 1;
// CMz axes: s uniform in log(1 + s / kCMzSScale), z_e in atanh(z_e) + kZeLinear z_e.
constexpr double kCMzSScale = 0.5;
constexpr double kZeLinear = 1.5;

// ---------------------------------------------------------------------------
// Validation and grids.

bool GFixed(const MedullaRange& r) { return r.g_lo == r.g_hi; }

void CheckInputs(const MedullaSettings& st, const MedullaRange& r) {
  CHECK_GT(st.walks_per_node, 0);
  CHECK_GT(st.cm_walks_per_node, 0);
  CHECK_GE(st.n_s_cn, 2);
  CHECK_GE(st.n_s_cm, 2);
  CHECK_GE(st.n_psi, 3);
  CHECK_EQ(st.n_psi % 2, 1) << "n_psi must be odd (psi = 0 is a node)";
  CHECK_GE(st.n_ze, 3);
  CHECK_EQ(st.n_ze % 2, 1) << "n_ze must be odd (z_e = 0 is a node)";
  CHECK_GE(st.n_phi, 8);
  CHECK_EQ(st.n_phi % 2, 0) << "n_phi must be even (bins symmetric about 0)";
  CHECK_GE(st.n_zs, 4);
  CHECK_EQ(st.n_zs % 2, 0) << "n_zs must be even (bins symmetric about 0)";
  if (!GFixed(r)) CHECK_GE(st.n_g, 2);
  CHECK_GT(r.s_cn_max, 0.0);
  CHECK_GT(r.s_cm_max, 0.0);
  CHECK_GT(r.ze_max, 0.0);
  CHECK_LT(r.ze_max, 1.0);
  CHECK_GT(r.g_lo, -1.0);
  CHECK_LT(r.g_hi, 1.0);
  CHECK_LE(r.g_lo, r.g_hi);
}

// Node k of a uniform axis on [lo, hi] with n nodes.
double UniformNode(double lo, double hi, int n, int k) {
  return k == n - 1 ? hi : lo + (hi - lo) * k / (n - 1);
}

// ---------------------------------------------------------------------------
// Simulation of the nodes.

struct NodeTask {
  int table;       // kTableCN or kTableCM
  int index;       // node index within its table's simulated half
  double s, a, g;  // a = psi (CN) or z_e (CM)
  double cost;     // expected collisions per walk, 1 + 2 s_eff
  int walks;
  double centre = 0.0;  // CM: the centre a of the exit coordinate
};

// Walks at a node of expected cost c (collisions per walk): the per-walk
// variance of the normalised histograms is nearly independent of s, so
// walks ~ 1 / sqrt(c) minimises the summed variance for a given total cost.
int WalksForCost(int walks_per_node, double cost) {
  return std::max(16, static_cast<int>(std::lround(walks_per_node / std::sqrt(cost))));
}

// The bin of the exit coordinate u = (z - a) / (1 - a z) among n_zs equal bins
// of [-1, 1].
int UBin(double z, double a, int n_zs) {
  const double u = (z - a) / (1.0 - a * z);
  int m = static_cast<int>(std::floor((u + 1.0) * (0.5 * n_zs)));
  return std::min(std::max(m, 0), n_zs - 1);
}

// CN node: the normalised phi histogram (densities per radian, mass 1) and
// Lbar, both ratio estimators over the walk's expected-value tallies.
void SimulateCNNode(const MedullaSettings& st, const NodeTask& task, double* density,
                    double* lbar) {
  const int nb = st.n_phi;
  std::vector<double> hist(nb, 0.0);
  double total = 0.0, length_sum = 0.0;
  MedullaRng rng(MedullaNodeSeed(st.seed, kTableCN, task.index));
  MedullaEntry entry;
  entry.s = task.s;
  entry.g = task.g;
  entry.x = std::sin(task.a);
  entry.z_e = 0.0;
  for (int j = 0; j < task.walks; ++j) {
    EfficientMedullaWalk(entry, &rng, [&](const MedullaVec3& d, double length, double w) {
      hist[MedullaAzimuthBin(d, nb)] += w;
      total += w;
      length_sum += w * length;
    });
  }
  CHECK_GT(total, 0.0) << "no escape tallied at s=" << task.s << " psi=" << task.a;
  const double scale = nb / (2.0 * M_PI * total);
  for (int l = 0; l < nb; ++l) density[l] = hist[l] * scale;
  *lbar = length_sum / total;
}

// CM node: the normalised histogram of the exit coordinate u = (z_s - a) /
// (1 - a z_s), a = task.centre (density per unit u, mass 1), x stratified on
// [0, 1] (the z_s distribution is even in x), each walk weighted by its
// probability P(x) to scatter.
void SimulateCMNode(const MedullaSettings& st, const NodeTask& task, double* density) {
  const int nz = st.n_zs;
  std::vector<double> hist(nz, 0.0);
  double total = 0.0;
  MedullaRng rng(MedullaNodeSeed(st.seed, kTableCM, task.index));
  MedullaEntry entry;
  entry.s = task.s;
  entry.g = task.g;
  entry.z_e = task.a;
  const int walks = task.walks;
  for (int j = 0; j < walks; ++j) {
    entry.x = (j + rng.Uniform()) / walks;
    // P(x) / s, whose s -> 0 limit is the chord L0(x): the scale cancels in
    // the normalisation, and s = 0 stays well defined.
    const double l0 = medulla_internal::EntryChord(entry.x, entry.z_e);
    const double prob = entry.s > 0.0 ? -std::expm1(-entry.s * l0) / entry.s : l0;
    EfficientMedullaWalk(entry, &rng, [&](const MedullaVec3& d, double, double w) {
      hist[UBin(d.z, task.centre, nz)] += prob * w;
      total += prob * w;
    });
  }
  CHECK_GT(total, 0.0) << "no escape tallied at s=" << task.s << " z_e=" << task.a;
  const double scale = nz / (2.0 * total);
  for (int m = 0; m < nz; ++m) density[m] = hist[m] * scale;
}

// Runs fn(task) for every task on num_threads threads, most expensive first.
// Polls `cancelled` before each task (a node takes milliseconds); throws
// Interruption once it returned true, after the running tasks ended.
template <typename Fn>
void RunParallel(std::vector<NodeTask>* tasks, int num_threads, const CancelCheck& cancelled, Fn fn) {
  std::stable_sort(tasks->begin(), tasks->end(), [](const NodeTask& a, const NodeTask& b) {
    return a.cost * a.walks > b.cost * b.walks;
  });
  std::atomic<size_t> next{0};
  std::atomic<bool> stopped{false};
  auto worker = [&]() {
    for (size_t k = next++; k < tasks->size() && !stopped; k = next++) {
      if (IsCancelled(cancelled)) {
        stopped = true;
        break;
      }
      fn((*tasks)[k]);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < num_threads; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  if (stopped) throw Interruption("medulla profiles interrupted");
}

// ---------------------------------------------------------------------------
// Fitting: prefilter along the interpolating axes of a row-major 4D array.

using Dims = std::array<int, 4>;

size_t Volume(const Dims& d) { return static_cast<size_t>(d[0]) * d[1] * d[2] * d[3]; }

// Replaces axis `axis` (n nodes) by its n + 2 interpolating coefficients;
// a one-node axis is left as is.
std::vector<double> PrefilterAxis(const std::vector<double>& in, Dims* dims, int axis) {
  const int n = (*dims)[axis];
  if (n == 1) return in;
  Dims out_dims = *dims;
  out_dims[axis] = n + 2;
  std::vector<double> out(Volume(out_dims));
  auto strides = [](const Dims& d) {
    Dims s;
    s[3] = 1;
    for (int k = 2; k >= 0; --k) s[k] = s[k + 1] * d[k + 1];
    return s;
  };
  const Dims si = strides(*dims), so = strides(out_dims);
  Dims idx{0, 0, 0, 0};
  const Dims& d = *dims;
  for (idx[0] = 0; idx[0] < (axis == 0 ? 1 : d[0]); ++idx[0])
    for (idx[1] = 0; idx[1] < (axis == 1 ? 1 : d[1]); ++idx[1])
      for (idx[2] = 0; idx[2] < (axis == 2 ? 1 : d[2]); ++idx[2])
        for (idx[3] = 0; idx[3] < (axis == 3 ? 1 : d[3]); ++idx[3]) {
          size_t oi = 0, oo = 0;
          for (int k = 0; k < 4; ++k) {
            oi += static_cast<size_t>(idx[k]) * si[k];
            oo += static_cast<size_t>(idx[k]) * so[k];
          }
          InterpolatingCubicBSplineCoefficients(in.data() + oi, n, si[axis], out.data() + oo,
                                                so[axis]);
        }
  *dims = out_dims;
  return out;
}

std::vector<double> PrefilterAxes012(std::vector<double> v, Dims dims) {
  for (int axis = 0; axis < 3; ++axis) v = PrefilterAxis(v, &dims, axis);
  return v;
}

// ---------------------------------------------------------------------------
// Cache file.

uint64_t Fnv1a(const void* data, size_t n, uint64_t h = 1469598103934665603ULL) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ULL;
  }
  return h;
}

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable<T>::value, "POD only");
    const char* p = reinterpret_cast<const char*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  void PutArray(const std::vector<double>& v) {
    const char* p = reinterpret_cast<const char*>(v.data());
    bytes_.insert(bytes_.end(), p, p + v.size() * sizeof(double));
  }
  std::vector<char>& bytes() { return bytes_; }

 private:
  std::vector<char> bytes_;
};

class ByteReader {
 public:
  ByteReader(const char* data, size_t size) : data_(data), size_(size) {}
  template <typename T>
  bool Get(T* v) {
    if (pos_ + sizeof(T) > size_) return false;
    std::memcpy(v, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool GetArray(std::vector<double>* v) {
    const size_t n = v->size() * sizeof(double);
    if (pos_ + n > size_) return false;
    std::memcpy(v->data(), data_ + pos_, n);
    pos_ += n;
    return true;
  }
  size_t pos() const { return pos_; }

 private:
  const char* data_;
  size_t size_;
  size_t pos_ = 0;
};

// The fields that define the result (not num_threads), in file order.
void PutKey(const MedullaSettings& st, const MedullaRange& r, ByteWriter* w) {
  w->Put(kCacheFormatVersion);
  for (int v : {st.walks_per_node, st.cm_walks_per_node, st.n_s_cn, st.n_psi, st.n_g, st.n_phi,
                st.n_s_cm, st.n_ze, st.n_zs, st.version}) {
    w->Put(static_cast<int32_t>(v));
  }
  w->Put(st.seed);
  for (double v : {r.s_cn_max, r.s_cm_max, r.ze_max, r.g_lo, r.g_hi}) w->Put(v);
}

std::string GetEnv(const char* name) {
  const char* v = std::getenv(name);
  return v == nullptr ? std::string() : std::string(v);
}

}  // namespace

// ---------------------------------------------------------------------------

MedullaRange DefaultMedullaRange() {
  const double kappa_max = 1.0 - 1e-4;
  const double sigma_max = 20.0;
  const double eta_min = 1.01;
  const double sin_t_max = 1.0 / eta_min;
  const double cos_t_min = std::sqrt(1.0 - sin_t_max * sin_t_max);
  MedullaRange r;
  r.s_cn_max = sigma_max * kappa_max / cos_t_min;
  r.s_cm_max = sigma_max * kappa_max;
  r.ze_max = sin_t_max;
  r.g_lo = -0.9;
  r.g_hi = 0.95;
  return r;
}

void MedullaProfiles::AllocateTables() {
  const MedullaSettings& st = settings_;
  auto set = [&](MedullaAxis axis, AxisMap::Kind kind, int n, double lo, double hi) {
    AxisMap& m = axes_[static_cast<int>(axis)];
    m.kind = kind;
    m.n = n;
    m.lo = lo;
    m.hi = hi;
    auto f = [&](double x) {
      double v, d;
      m.Apply(x, &v, &d);
      return v;
    };
    m.offset = f(lo);
    m.scale = n > 1 ? (n - 1) / (f(hi) - f(lo)) : 0.0;
  };
  set(MedullaAxis::kSCN, AxisMap::kLog1p, st.n_s_cn, 0.0, range_.s_cn_max);
  axes_[int(MedullaAxis::kSCM)].log_scale = 1.0 / kCMzSScale;
  set(MedullaAxis::kSCM, AxisMap::kLog1p, st.n_s_cm, 0.0, range_.s_cm_max);
  set(MedullaAxis::kPsi, AxisMap::kLinear, st.n_psi, -M_PI / 2, M_PI / 2);
  axes_[int(MedullaAxis::kZe)].linear_weight = kZeLinear;
  set(MedullaAxis::kZe, AxisMap::kAtanhLinear, st.n_ze, -range_.ze_max, range_.ze_max);
  set(MedullaAxis::kG, AxisMap::kAtanh, NumG(), range_.g_lo, range_.g_hi);
  const size_t gc = NumG() == 1 ? 1 : NumG() + 2;
  lbar_.assign(static_cast<size_t>(st.n_s_cn + 2) * (st.n_psi + 2) * gc, 0.0);
  cn_.assign(lbar_.size() * CNRowStride(), 0.0);
  cm_.assign(static_cast<size_t>(st.n_s_cm) * (st.n_ze + 2) * NumG() * (st.n_zs + 4), 0.0);
  const std::vector<double> s_nodes = Nodes(MedullaAxis::kSCM), g_nodes = Nodes(MedullaAxis::kG);
  cm_centre_.assign(static_cast<size_t>(st.n_s_cm) * NumG(), 0.0);
  for (int i = 0; i < st.n_s_cm; ++i)
    for (int k = 0; k < NumG(); ++k) {
      cm_centre_[i * NumG() + k] = CMzCentreStrength(s_nodes[i], g_nodes[k]);
    }
}

std::vector<double> MedullaProfiles::Nodes(MedullaAxis axis) const {
  std::vector<double> nodes;
  switch (axis) {
    case MedullaAxis::kSCN:
    case MedullaAxis::kSCM: {
      const bool cn = axis == MedullaAxis::kSCN;
      const int n = cn ? settings_.n_s_cn : settings_.n_s_cm;
      const double s_max = cn ? range_.s_cn_max : range_.s_cm_max;
      const double ls = axes_[static_cast<int>(axis)].log_scale;
      for (int k = 0; k < n; ++k) {
        nodes.push_back(k == n - 1 ? s_max : std::expm1(std::log1p(s_max * ls) * k / (n - 1)) / ls);
      }
      break;
    }
    case MedullaAxis::kPsi:
      for (int k = 0; k < settings_.n_psi; ++k) {
        nodes.push_back(UniformNode(-M_PI / 2, M_PI / 2, settings_.n_psi, k));
      }
      nodes[settings_.n_psi / 2] = 0.0;
      break;
    case MedullaAxis::kZe: {
      // Invert f(z) = atanh(z) + kZeLinear z (increasing) at f = f(-ze_max) + k / scale
      // by bisection; the ends exactly, the middle node exactly 0.
      const AxisMap& m = axes_[static_cast<int>(MedullaAxis::kZe)];
      const int n = settings_.n_ze;
      for (int k = 0; k < n; ++k) {
        const double target = m.offset + k / m.scale;
        double lo = -1.0, hi = 1.0;
        for (int it = 0; it < 200 && hi - lo > 0.0; ++it) {
          const double mid = 0.5 * (lo + hi);
          if (mid <= lo || mid >= hi) break;
          double f, df;
          m.Apply(mid, &f, &df);
          (f < target ? lo : hi) = mid;
        }
        nodes.push_back(k == 0 ? -range_.ze_max : (k == n - 1 ? range_.ze_max : 0.5 * (lo + hi)));
      }
      nodes[n / 2] = 0.0;
      break;
    }
    case MedullaAxis::kG: {
      const int n = NumG();
      if (n == 1) return {range_.g_lo};
      const double a = std::atanh(range_.g_lo), b = std::atanh(range_.g_hi);
      for (int k = 0; k < n; ++k) {
        nodes.push_back(k == 0 ? range_.g_lo
                               : (k == n - 1 ? range_.g_hi : std::tanh(UniformNode(a, b, n, k))));
      }
      break;
    }
  }
  return nodes;
}

double MedullaProfiles::Coordinate(MedullaAxis axis, double x) const {
  const AxisMap& m = axes_[static_cast<int>(axis)];
  if (m.n == 1) return 0.0;
  double f, df;
  m.Apply(x, &f, &df);
  return (f - m.offset) * m.scale;
}

double MedullaProfiles::CMzCentreStrength(double s, double g) {
  // Chosen by measurement (docs/model.md): centring helps where the profile has a narrow
  // peak that moves with z_e and hurts broad profiles near |z_e| -> 1.
  if (g >= 0.75 && s * (1.0 - g) <= 0.25) return 1.0;
  if (g <= -0.75 && (g <= -0.85 || s * (1.0 + g) <= 0.5)) return -1.0;
  return 0.0;
}

std::vector<MedullaProfiles::CMzBlendTerm> MedullaProfiles::CMzBlend(double s, double z_e,
                                                                   double g) const {
  const AxisWeights as = LocalCubicWeights(axes_[int(MedullaAxis::kSCM)], s);
  const AxisWeights ag = LocalCubicWeights(axes_[int(MedullaAxis::kG)], g);
  const double zm = range_.ze_max;
  const double zec = z_e > -zm ? (z_e < zm ? z_e : zm) : -zm;
  std::vector<CMzBlendTerm> terms;
  for (int i = 0; i < as.count; ++i)
    for (int k = 0; k < ag.count; ++k) {
      CMzBlendTerm t;
      t.weight = as.w[i] * ag.w[k];
      t.centre = cm_centre_[(as.base + i) * NumG() + ag.base + k] * zec;
      terms.push_back(t);
    }
  return terms;
}

double MedullaProfiles::PhiControls(double s, double psi, double g, double* c) const {
  Term terms[64];
  const int n_terms = CNTerms(s, psi, g, false, terms);
  const int nb = settings_.n_phi;
  std::fill(c, c + nb, 0.0);
  for (int m = 0; m < n_terms; ++m) {
    const double* row = cn_.data() + static_cast<size_t>(terms[m].row) * CNRowStride() + 2;
    for (int l = 0; l < nb; ++l) c[l] += terms[m].w * row[l];
  }
  double sum = 0.0;
  for (int l = 0; l < nb; ++l) {
    c[l] = std::max(c[l], 0.0);
    sum += c[l];
  }
  return sum;
}

double MedullaProfiles::PdfFromControls(const double* c, double sum, double phi) const {
  if (!(sum > 0.0)) return 1.0 / (2.0 * M_PI);
  int idx[4], first;
  double w[4], dw[4];
  PeriodicPhiWeights(phi, idx, &first, w, dw);
  double v = 0.0;
  for (int k = 0; k < 4; ++k) v += c[idx[k]] * w[k];
  return v / (sum * (2.0 * M_PI / settings_.n_phi));
}

MedullaPhiDistribution MedullaProfiles::PhiDistribution(double s, double psi, double g) const {
  CHECK_LE(settings_.n_phi, MedullaPhiDistribution::kMaxBins);
  MedullaPhiDistribution d;
  d.profiles_ = this;
  d.sum_ = PhiControls(s, psi, g, d.c_.data());
  return d;
}

double MedullaPhiDistribution::Pdf(double phi) const {
  return profiles_->PdfFromControls(c_.data(), sum_, phi);
}

double MedullaPhiDistribution::Sample(double u1, double u2, double* pdf) const {
  const int nb = profiles_->settings().n_phi;
  const double dphi = 2.0 * M_PI / nb;
  double phi;
  if (!(sum_ > 0.0)) {
    phi = -M_PI + 2.0 * M_PI * u1;  // degenerate table: uniform
  } else {
    // Pick bin l with probability c_l / sum.
    const double target = u1 * sum_;
    double acc = 0.0;
    int l = nb - 1;
    for (int k = 0; k < nb; ++k) {
      acc += c_[k];
      if (target < acc && c_[k] > 0.0) {
        l = k;
        break;
      }
    }
    while (c_[l] <= 0.0) --l;  // only if rounding ran past the last non-zero bin
    const double x = SampleCardinalCubicBSpline(u2);
    phi = -M_PI + (l + 0.5 + x) * dphi;
    phi -= 2.0 * M_PI * std::floor((phi + M_PI) / (2.0 * M_PI));
    if (!(phi >= -M_PI && phi < M_PI)) phi = -M_PI;
  }
  if (pdf != nullptr) *pdf = Pdf(phi);
  return phi;
}

double MedullaProfiles::PdfPhi(double s, double psi, double g, double phi) const {
  return PhiDistribution(s, psi, g).Pdf(phi);
}

double MedullaProfiles::SamplePhi(double s, double psi, double g, double u1, double u2,
                                  double* pdf) const {
  return PhiDistribution(s, psi, g).Sample(u1, u2, pdf);
}

// ---------------------------------------------------------------------------
// Build.

MedullaProfiles MedullaProfiles::Build(const MedullaSettings& settings,
                                       const MedullaRange& range, const CancelCheck& cancelled) {
  CheckInputs(settings, range);
  LOG(INFO) << "Building medulla profiles";
  const auto start = std::chrono::steady_clock::now();
  MedullaProfiles p;
  p.settings_ = settings;
  p.range_ = range;
  p.AllocateTables();
  const size_t cn_size = p.cn_.size(), lbar_size = p.lbar_.size();
  const MedullaSettings& st = p.settings_;
  const int ng = p.NumG();
  const std::vector<double> s_cn = p.Nodes(MedullaAxis::kSCN);
  const std::vector<double> s_cm = p.Nodes(MedullaAxis::kSCM);
  const std::vector<double> psi = p.Nodes(MedullaAxis::kPsi);
  const std::vector<double> ze = p.Nodes(MedullaAxis::kZe);
  const std::vector<double> gs = p.Nodes(MedullaAxis::kG);
  const int half_psi = st.n_psi / 2 + 1;  // psi >= 0 nodes: mid .. n_psi-1
  const int half_ze = st.n_ze / 2 + 1;

  // Simulated halves: [s][a >= 0][g][bins].
  std::vector<NodeTask> tasks;
  for (int i = 0; i < st.n_s_cn; ++i)
    for (int j = 0; j < half_psi; ++j)
      for (int k = 0; k < ng; ++k) {
        const int index = (i * half_psi + j) * ng + k;
        const double a = psi[st.n_psi / 2 + j];
        // Mean collisions per walk ~ 2 s cos(psi) (the chord is 2 cos(psi)).
        const double cost = 1.0 + 2.0 * s_cn[i] * std::cos(a);
        tasks.push_back({static_cast<int>(kTableCN), index, s_cn[i], a, gs[k], cost,
                         WalksForCost(st.walks_per_node, cost)});
      }
  for (int i = 0; i < st.n_s_cm; ++i)
    for (int j = 0; j < half_ze; ++j)
      for (int k = 0; k < ng; ++k) {
        const int index = (i * half_ze + j) * ng + k;
        const double a = ze[st.n_ze / 2 + j];
        // x uniform: the mean chord is pi / 2 times 1 / cos t for the entry;
        // the collisions per walk grow like the chord's optical length.
        const double cost = 1.0 + 0.5 * M_PI * s_cm[i] / std::sqrt(1.0 - a * a);
        tasks.push_back({static_cast<int>(kTableCM), index, s_cm[i], a, gs[k], cost,
                         WalksForCost(st.cm_walks_per_node, cost),
                         p.cm_centre_[i * ng + k] * a});
      }
  std::vector<double> cn_half(static_cast<size_t>(st.n_s_cn) * half_psi * ng * st.n_phi);
  std::vector<double> lbar_half(static_cast<size_t>(st.n_s_cn) * half_psi * ng);
  std::vector<double> cm_half(static_cast<size_t>(st.n_s_cm) * half_ze * ng * st.n_zs);
  const int threads = st.num_threads > 0
                          ? st.num_threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  RunParallel(&tasks, threads, cancelled, [&](const NodeTask& t) {
    if (t.table == static_cast<int>(kTableCN)) {
      SimulateCNNode(st, t, cn_half.data() + static_cast<size_t>(t.index) * st.n_phi,
                     lbar_half.data() + t.index);
    } else {
      SimulateCMNode(st, t, cm_half.data() + static_cast<size_t>(t.index) * st.n_zs);
    }
  });

  // Full node arrays by symmetry.
  const int nb = st.n_phi, nz = st.n_zs;
  std::vector<double> cn_nodes(static_cast<size_t>(st.n_s_cn) * st.n_psi * ng * nb);
  std::vector<double> lbar_nodes(static_cast<size_t>(st.n_s_cn) * st.n_psi * ng);
  for (int i = 0; i < st.n_s_cn; ++i)
    for (int j = 0; j < st.n_psi; ++j)
      for (int k = 0; k < ng; ++k) {
        const int jh = std::abs(j - st.n_psi / 2);
        const size_t src = (static_cast<size_t>(i) * half_psi + jh) * ng + k;
        const size_t dst = (static_cast<size_t>(i) * st.n_psi + j) * ng + k;
        const double* h = cn_half.data() + src * nb;
        double* out = cn_nodes.data() + dst * nb;
        for (int l = 0; l < nb; ++l) {
          const double mirrored = h[nb - 1 - l];
          if (jh == 0) {
            out[l] = 0.5 * (h[l] + mirrored);  // psi = 0: CN even in phi
          } else {
            out[l] = j > st.n_psi / 2 ? h[l] : mirrored;
          }
        }
        lbar_nodes[dst] = lbar_half[src];
      }
  std::vector<double> cm_nodes(static_cast<size_t>(st.n_s_cm) * st.n_ze * ng * nz);
  for (int i = 0; i < st.n_s_cm; ++i)
    for (int j = 0; j < st.n_ze; ++j)
      for (int k = 0; k < ng; ++k) {
        const int jh = std::abs(j - st.n_ze / 2);
        const size_t src = (static_cast<size_t>(i) * half_ze + jh) * ng + k;
        const size_t dst = (static_cast<size_t>(i) * st.n_ze + j) * ng + k;
        const double* h = cm_half.data() + src * nz;
        double* out = cm_nodes.data() + dst * nz;
        for (int m = 0; m < nz; ++m) {
          const double mirrored = h[nz - 1 - m];
          if (jh == 0) {
            out[m] = 0.5 * (h[m] + mirrored);  // z_e = 0: CMz even in z_s
          } else {
            out[m] = j > st.n_ze / 2 ? h[m] : mirrored;
          }
        }
      }

  // Spline coefficients.
  const std::vector<double> cn_inner = PrefilterAxes012(cn_nodes, {st.n_s_cn, st.n_psi, ng, nb});
  // phi: two periodic ghosts each side, so that any 4 neighbours are contiguous.
  CHECK_EQ(cn_inner.size() / nb * p.CNRowStride(), p.cn_.size());
  for (size_t r = 0; r < cn_inner.size() / nb; ++r) {
    const double* in = cn_inner.data() + r * nb;
    double* out = p.cn_.data() + r * p.CNRowStride();
    for (int l = -2; l < nb + 2; ++l) out[l + 2] = in[(l + nb) % nb];
  }
  p.lbar_ = PrefilterAxes012(lbar_nodes, {st.n_s_cn, st.n_psi, ng, 1});
  // CMz: interpolating in z_e only (s and g are interpolated locally, node by
  // node, each in its own exit coordinate).
  Dims cm_dims{st.n_s_cm, st.n_ze, ng, nz};
  const std::vector<double> cm_inner = PrefilterAxis(cm_nodes, &cm_dims, 1);
  // z_s: even reflection of the control points at +-1 (two ghosts each side).
  const size_t rows = cm_inner.size() / nz;
  CHECK_EQ(rows * (nz + 4), p.cm_.size());
  for (size_t r = 0; r < rows; ++r) {
    const double* in = cm_inner.data() + r * nz;
    double* out = p.cm_.data() + r * (nz + 4);
    for (int m = 0; m < nz; ++m) out[m + 2] = in[m];
    out[1] = in[0];
    out[0] = in[1];
    out[nz + 2] = in[nz - 1];
    out[nz + 3] = in[nz - 2];
  }
  CHECK_EQ(p.cn_.size(), cn_size);
  CHECK_EQ(p.lbar_.size(), lbar_size);

  p.build_seconds_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int64_t walks = 0;
  for (const NodeTask& t : tasks) walks += t.walks;
  LOG(INFO) << "Medulla profiles built in " << p.build_seconds_ << " s (" << tasks.size()
            << " nodes, " << walks << " walks, " << threads << " threads, "
            << p.bytes() / 1024 << " KiB)";
  return p;
}

// ---------------------------------------------------------------------------
// Cache.

std::string MedullaProfiles::DefaultCacheDir() {
  std::string dir = GetEnv("HAIRCERES_CACHE_DIR");
  if (!dir.empty()) return dir;
  dir = GetEnv("XDG_CACHE_HOME");
  if (!dir.empty()) return dir + "/hairceres";
  dir = GetEnv("HOME");
  if (!dir.empty()) return dir + "/.cache/hairceres";
  return "";
}

std::string MedullaProfiles::CachePath(const MedullaSettings& settings,
                                       const MedullaRange& range, const std::string& cache_dir) {
  ByteWriter key;
  PutKey(settings, range, &key);
  const uint64_t h = Fnv1a(key.bytes().data(), key.bytes().size());
  char name[64];
  std::snprintf(name, sizeof(name), "medulla_profiles_%016llx.bin",
                static_cast<unsigned long long>(h));
  return (std::filesystem::path(cache_dir) / name).string();
}

bool MedullaProfiles::Save(const std::string& path) const {
  ByteWriter w;
  for (char c : kMagic) w.Put(c);
  PutKey(settings_, range_, &w);
  w.Put(build_seconds_);
  for (const std::vector<double>* v : {&cn_, &lbar_, &cm_}) w.Put(static_cast<uint64_t>(v->size()));
  w.PutArray(cn_);
  w.PutArray(lbar_);
  w.PutArray(cm_);
  const uint64_t checksum = Fnv1a(w.bytes().data(), w.bytes().size());
  w.Put(checksum);

  std::error_code ec;
  const std::filesystem::path final_path(path);
  if (final_path.has_parent_path()) std::filesystem::create_directories(final_path.parent_path(), ec);
  std::random_device rd;
  std::ostringstream tmp;
  tmp << path << ".tmp." << ::getpid() << "." << std::hex << rd();
  {
    std::ofstream out(tmp.str(), std::ios::binary | std::ios::trunc);
    out.write(w.bytes().data(), static_cast<std::streamsize>(w.bytes().size()));
    out.close();
    if (!out) {
      LOG(WARNING) << "Could not write the medulla profile cache " << tmp.str();
      std::filesystem::remove(tmp.str(), ec);
      return false;
    }
  }
  std::filesystem::rename(tmp.str(), final_path, ec);
  if (ec) {
    LOG(WARNING) << "Could not rename " << tmp.str() << " to " << path << ": " << ec.message();
    std::filesystem::remove(tmp.str(), ec);
    return false;
  }
  return true;
}

std::unique_ptr<MedullaProfiles> MedullaProfiles::Load(const std::string& path,
                                                       const MedullaSettings& settings,
                                                       const MedullaRange& range,
                                                       std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error != nullptr) *error = why;
    return std::unique_ptr<MedullaProfiles>();
  };
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return fail("cannot open " + path);
  const std::streamsize size = in.tellg();
  if (size < 0) return fail("cannot size " + path);
  std::vector<char> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (!in.read(bytes.data(), size)) return fail("cannot read " + path);

  ByteReader r(bytes.data(), bytes.size());
  char magic[8];
  for (char& c : magic) {
    if (!r.Get(&c)) return fail("truncated header");
  }
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) return fail("bad magic");
  ByteWriter key;
  PutKey(settings, range, &key);
  if (bytes.size() < sizeof(kMagic) + key.bytes().size()) return fail("truncated header");
  if (std::memcmp(bytes.data() + sizeof(kMagic), key.bytes().data(), key.bytes().size()) != 0) {
    return fail("format version, settings or range differ");
  }
  ByteReader body(bytes.data() + sizeof(kMagic) + key.bytes().size(),
                  bytes.size() - sizeof(kMagic) - key.bytes().size());
  auto p = std::unique_ptr<MedullaProfiles>(new MedullaProfiles());
  CheckInputs(settings, range);
  p->settings_ = settings;
  p->range_ = range;
  p->AllocateTables();
  if (!body.Get(&p->build_seconds_)) return fail("truncated header");
  for (const std::vector<double>* v : {&p->cn_, &p->lbar_, &p->cm_}) {
    uint64_t n;
    if (!body.Get(&n)) return fail("truncated header");
    if (n != v->size()) return fail("table sizes differ");
  }
  if (!body.GetArray(&p->cn_) || !body.GetArray(&p->lbar_) || !body.GetArray(&p->cm_)) {
    return fail("truncated tables");
  }
  const size_t checked = sizeof(kMagic) + key.bytes().size() + body.pos();
  uint64_t checksum;
  if (!body.Get(&checksum)) return fail("truncated checksum");
  if (checked + sizeof(checksum) != bytes.size()) return fail("trailing bytes");
  if (checksum != Fnv1a(bytes.data(), checked)) return fail("checksum mismatch");
  return p;
}

std::shared_ptr<const MedullaProfiles> MedullaProfiles::LoadOrBuild(
    const MedullaSettings& settings, const MedullaRange& range, std::string cache_dir,
    const CancelCheck& cancelled) {
  CheckInputs(settings, range);
  if (cache_dir.empty()) cache_dir = DefaultCacheDir();
  if (cache_dir.empty()) {
    LOG(WARNING) << "No cache directory (set HAIRCERES_CACHE_DIR): building medulla profiles "
                    "without caching";
    return std::make_shared<const MedullaProfiles>(Build(settings, range, cancelled));
  }
  const std::string path = CachePath(settings, range, cache_dir);
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    std::string error;
    std::unique_ptr<MedullaProfiles> loaded = Load(path, settings, range, &error);
    if (loaded != nullptr) {
      VLOG(1) << "Loaded medulla profiles from " << path;
      return std::shared_ptr<const MedullaProfiles>(std::move(loaded));
    }
    LOG(WARNING) << "Rebuilding the medulla profile cache " << path << ": " << error;
  }
  auto built = std::make_shared<const MedullaProfiles>(Build(settings, range, cancelled));
  if (built->Save(path)) LOG(INFO) << "Cached medulla profiles in " << path;
  return built;
}

}  // namespace hairceres
