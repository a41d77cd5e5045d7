// The estimator's parameter block: the ten fur parameters with their units and
// the bounds the solvers enforce (../shared/spec/fur-model.md), and their JSON form.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/fur_params.h"
#include "render/rng.h"

namespace hairceres {

struct ParamBounds {
  double lower;
  double upper;
  double range() const { return upper - lower; }
};

// kappa is open (0, 1) in the model; the solver works on [1e-4, 1 - 1e-4].
inline constexpr std::array<ParamBounds, kNumFurParams> kFurParamBounds = {{
    {0.0, 10.0},          // alpha, degrees
    {0.5, 30.0},          // beta_m, degrees
    {0.5, 60.0},          // beta_n, degrees
    {1.01, 2.0},          // eta
    {0.05, 10.0},         // l
    {1e-4, 1.0 - 1e-4},   // kappa
    {0.0, 20.0},          // sigma_c_a, 1/radius
    {0.0, 20.0},          // sigma_m_s, 1/radius
    {0.0, 20.0},          // sigma_m_a, 1/radius
    {-0.9, 0.95},         // g
}};

inline constexpr std::array<std::string_view, kNumFurParams> kFurParamUnits = {
    "deg", "deg", "deg", "", "", "", "1/radius", "1/radius", "1/radius", ""};

// The centre of the bounds' box.
FurParams<double> BoundsCentre();
// A point drawn uniformly inside the bounds.
FurParams<double> UniformInBounds(Rng& rng);

// Whether parameter i is among `fixed` (indices, in any order).
bool IsFixed(const std::vector<int>& fixed, int i);
// The indices not among `fixed`, in order.
std::vector<int> FreeParameters(const std::vector<int>& fixed);

// A bad parameter file or value. The message names the source and the parameter.
class ParamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Index of a parameter by name, or -1.
int FurParamIndexOf(std::string_view name);

// Parses an object holding exactly the ten names with finite numbers inside
// their bounds (or kappa = 0: no medulla). `source` names the file (or other origin) in error messages.
FurParams<double> FurParamsFromJson(const nlohmann::json& j, const std::string& source);

// Reads and parses a parameter file; throws ParamError naming the file.
FurParams<double> LoadFurParams(const std::string& path);

// Parses a parameter file's text (LoadFurParams without the file).
FurParams<double> ParseFurParams(const std::string& text, const std::string& source);

nlohmann::json FurParamsToJson(const FurParams<double>& p);

}  // namespace hairceres
