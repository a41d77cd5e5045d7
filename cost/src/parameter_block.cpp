#include "cost/parameter_block.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hairceres {

int FurParamIndexOf(std::string_view name) {
  for (int i = 0; i < kNumFurParams; ++i) {
    if (kFurParamNames[i] == name) return i;
  }
  return -1;
}

bool IsFixed(const std::vector<int>& fixed, int i) {
  return std::find(fixed.begin(), fixed.end(), i) != fixed.end();
}

FurParams<double> BoundsCentre() {
  FurParams<double> centre;
  for (int i = 0; i < kNumFurParams; ++i) centre[i] = 0.5 * (kFurParamBounds[i].lower + kFurParamBounds[i].upper);
  return centre;
}

FurParams<double> UniformInBounds(Rng& rng) {
  FurParams<double> p;
  for (int i = 0; i < kNumFurParams; ++i) p[i] = rng.Uniform(kFurParamBounds[i].lower, kFurParamBounds[i].upper);
  return p;
}

std::vector<int> FreeParameters(const std::vector<int>& fixed) {
  std::vector<int> free;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (!IsFixed(fixed, i)) free.push_back(i);
  }
  return free;
}

FurParams<double> FurParamsFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw ParamError(source + ": parameters must be a JSON object");
  FurParams<double> p;
  std::array<bool, kNumFurParams> seen{};
  for (const auto& [key, value] : j.items()) {
    const int i = FurParamIndexOf(key);
    if (i < 0) throw ParamError(source + ": unknown parameter '" + key + "'");
    if (!value.is_number()) throw ParamError(source + ": parameter '" + key + "' is not a number");
    const double x = value.get<double>();
    if (!std::isfinite(x)) throw ParamError(source + ": parameter '" + key + "' is not finite");
    const ParamBounds& b = kFurParamBounds[i];
    // kappa = 0 exactly is no point of the bounds but the fibre without
    // medulla (the "medulla" effect off, render/effects.h).
    const bool no_medulla = i == kKappa && x == 0.0;
    if ((x < b.lower || x > b.upper) && !no_medulla) {
      std::ostringstream msg;
      msg << source << ": parameter '" << key << "' = " << x << " is outside its bounds ["
          << b.lower << ", " << b.upper << "]";
      throw ParamError(msg.str());
    }
    p[i] = x;
    seen[i] = true;
  }
  for (int i = 0; i < kNumFurParams; ++i) {
    if (!seen[i]) {
      throw ParamError(source + ": missing parameter '" + std::string(kFurParamNames[i]) + "'");
    }
  }
  return p;
}

FurParams<double> LoadFurParams(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ParamError(path + ": is a folder, not a parameter file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParamError(path + ": cannot open parameter file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseFurParams(text.str(), path);
}

FurParams<double> ParseFurParams(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ParamError(source + ": malformed JSON (" + std::string(e.what()) + ")");
  }
  return FurParamsFromJson(j, source);
}

nlohmann::json FurParamsToJson(const FurParams<double>& p) {
  nlohmann::json j = nlohmann::json::object();
  for (int i = 0; i < kNumFurParams; ++i) j[std::string(kFurParamNames[i])] = p[i];
  return j;
}

}  // namespace hairceres
