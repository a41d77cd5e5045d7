#include "render/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <memory>
#include <sstream>
#include <system_error>
#include <utility>

#include <OpenImageIO/imageio.h>
#include <glog/logging.h>

#include "render/atomic_file.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using OIIO::ImageInput;
using OIIO::ImageOutput;
using OIIO::ImageSpec;
using OIIO::TypeDesc;

constexpr const char* kChannelOrderAttribute = "hairceres:channels";

[[noreturn]] void Fail(const std::string& path, const std::string& problem) {
  throw ImageError(path + ": " + problem);
}

// OpenImageIO messages may span lines; ours are one line.
std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s.empty() ? std::string("unknown error") : s;
}

std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ",") + n;
  return s;
}

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> parts;
  std::stringstream in(s);
  std::string part;
  while (std::getline(in, part, ',')) parts.push_back(part);
  return parts;
}

unsigned char ToByte(double v) {
  return static_cast<unsigned char>(std::lround(255.0 * std::clamp(v, 0.0, 1.0)));
}

// 8-bit tone-mapped pixels; see WriteImage.
std::vector<unsigned char> ToneMapPng(const Image& image, double exposure) {
  const int n = image.num_channels();
  const bool has_alpha = n == 2 || n == 4;
  std::vector<unsigned char> bytes(image.pixels.size());
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const int c = static_cast<int>(i % n);
    const double x = image.pixels[i];
    const bool alpha = has_alpha && c == n - 1;
    // NaN maps to 0 through clamp's comparisons being false: force it.
    const double v = std::isnan(x) ? 0.0 : alpha ? x : std::clamp(exposure * x, 0.0, 1.0);
    bytes[i] = ToByte(alpha ? v : SrgbEncode(v));
  }
  return bytes;
}

struct RawImage {
  Image image;
  TypeDesc format;
  std::string color_space;
};

RawImage ReadRaw(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) Fail(path, "no such file");
  if (fs::is_directory(path, ec)) Fail(path, "is a folder, not an image");
  // Values as stored: no premultiplication of colour by alpha on read.
  ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = ImageInput::open(path, &config);
  if (!in) Fail(path, "not a readable image: " + OneLine(OIIO::geterror()));
  const ImageSpec& spec = in->spec();
  if (spec.deep) Fail(path, "deep images are not supported");
  if (spec.width <= 0 || spec.height <= 0 || spec.depth > 1 || spec.nchannels <= 0) {
    Fail(path, "unsupported image layout");
  }
  RawImage raw;
  raw.format = spec.format;
  raw.color_space = spec.get_string_attribute("oiio:ColorSpace");
  raw.image.width = spec.width;
  raw.image.height = spec.height;
  raw.image.channels = spec.channelnames;
  raw.image.channels.resize(spec.nchannels);
  raw.image.pixels.resize(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, TypeDesc::FLOAT, raw.image.pixels.data())) {
    Fail(path, "cannot read pixels: " + OneLine(in->geterror()));
  }
  const std::string order = spec.get_string_attribute(kChannelOrderAttribute);
  in->close();
  if (!order.empty()) {
    // Restore the order WriteImage was given, if the attribute is a
    // permutation of the channels read.
    const std::vector<std::string> wanted = Split(order);
    std::vector<int> source;
    for (const std::string& name : wanted) {
      const auto it = std::find(raw.image.channels.begin(), raw.image.channels.end(), name);
      if (it == raw.image.channels.end()) break;
      source.push_back(static_cast<int>(it - raw.image.channels.begin()));
    }
    std::vector<int> sorted = source;
    std::sort(sorted.begin(), sorted.end());
    const bool permutation = static_cast<int>(source.size()) == spec.nchannels &&
                             std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end();
    if (permutation) {
      std::vector<float> reordered(raw.image.pixels.size());
      const size_t n = source.size();
      for (size_t p = 0; p < reordered.size() / n; ++p) {
        for (size_t c = 0; c < n; ++c) reordered[p * n + c] = raw.image.pixels[p * n + source[c]];
      }
      raw.image.pixels = std::move(reordered);
      raw.image.channels = wanted;
    }
  }
  return raw;
}

bool IsFloat(const TypeDesc& format) {
  return format.basetype == TypeDesc::FLOAT || format.basetype == TypeDesc::HALF ||
         format.basetype == TypeDesc::DOUBLE;
}

// The decoding of integer-format values to linear; see ReadLuminanceImage.
// Nothing when an integer image declares no colour space.
std::optional<std::function<double(double)>> LinearDecoder(const RawImage& raw, TargetColorSpace space) {
  const auto linear = [](double v) { return v; };
  const auto srgb = [](double v) { return SrgbDecode(v); };
  if (IsFloat(raw.format) || space == TargetColorSpace::kLinear) return linear;
  if (space == TargetColorSpace::kSrgb) return srgb;
  std::string cs = raw.color_space;
  std::transform(cs.begin(), cs.end(), cs.begin(), [](unsigned char c) { return std::tolower(c); });
  if (cs.rfind("lin", 0) == 0) return linear;
  for (const char* prefix : {"gammacorrected", "gamma"}) {
    const std::string p(prefix);
    if (cs.rfind(p, 0) == 0) {
      const double gamma = std::atof(cs.c_str() + p.size());
      if (gamma > 0.0) return [gamma](double v) { return std::pow(v, gamma); };
    }
  }
  if (cs == "srgb") return srgb;
  return std::nullopt;
}

void CheckSize(const std::string& path, const Image& src, int expected_width, int expected_height) {
  if ((expected_width > 0 || expected_height > 0) && (src.width != expected_width || src.height != expected_height)) {
    Fail(path, "image is " + std::to_string(src.width) + "x" + std::to_string(src.height) + ", expected " +
                   std::to_string(expected_width) + "x" + std::to_string(expected_height));
  }
}

int FindChannel(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

}  // namespace

Image::Image(int width, int height, std::vector<std::string> channels)
    : width(width), height(height), channels(std::move(channels)) {
  CHECK_GE(width, 0);
  CHECK_GE(height, 0);
  pixels.assign(static_cast<size_t>(width) * height * this->channels.size(), 0.0f);
}

bool Image::IsValid() const {
  return width >= 1 && height >= 1 && !channels.empty() &&
         pixels.size() == static_cast<size_t>(width) * height * channels.size();
}

double SrgbEncode(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055; }
double SrgbDecode(double s) { return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4); }

void WriteImage(const std::string& path, const Image& image, const ImageWriteOptions& options) {
  CHECK(image.IsValid()) << path << ": invalid image " << image.width << "x" << image.height << " with "
                         << image.channels.size() << " channels and " << image.pixels.size() << " values";
  const std::string ext = LowerExtension(path);
  const bool exr = ext == ".exr";
  if (!exr && ext != ".png") Fail(path, "unsupported image extension \"" + ext + "\" (expected .exr or .png)");
  const int n = image.num_channels();
  if (!exr && n > 4) {
    Fail(path, "PNG holds 1 to 4 channels, the image has " + std::to_string(n) + " (write .exr)");
  }
  const std::string folder_problem = OutputFolderProblem(path);
  if (!folder_problem.empty()) Fail(path, folder_problem);

  ImageSpec spec(image.width, image.height, n, exr ? TypeDesc::FLOAT : TypeDesc::UINT8);
  spec.channelnames = image.channels;
  spec.alpha_channel = -1;  // keep the values as given: no premultiplication games
  std::vector<unsigned char> bytes;
  if (exr) {
    spec.attribute("compression", "zip");
    spec.attribute(kChannelOrderAttribute, Join(image.channels));
  } else {
    spec.attribute("oiio:ColorSpace", "sRGB");
    spec.attribute("oiio:UnassociatedAlpha", 1);  // our colour is not premultiplied: store it as is
    bytes = ToneMapPng(image, options.exposure);
  }

  // The plugin is chosen from the final name; the data goes to the temporary one.
  auto out = ImageOutput::create(path);
  if (!out) Fail(path, "no image writer: " + OneLine(OIIO::geterror()));
  AtomicFile file(path);
  if (!out->open(file.temp_path(), spec)) Fail(path, "cannot write: " + OneLine(out->geterror()));
  const bool wrote = exr ? out->write_image(TypeDesc::FLOAT, image.pixels.data())
                         : out->write_image(TypeDesc::UINT8, bytes.data());
  const std::string write_error = wrote ? "" : OneLine(out->geterror());
  const bool closed = out->close();
  if (!wrote) Fail(path, "cannot write: " + write_error);
  if (!closed) Fail(path, "cannot write: " + OneLine(out->geterror()));
  out.reset();
  if (const std::error_code ec = file.Commit()) {
    Fail(path, "cannot rename the temporary file into place: " + ec.message());
  }
}

Image ReadImage(const std::string& path) { return ReadRaw(path).image; }

Image ReadLuminanceImage(const std::string& path, int expected_width, int expected_height) {
  return ReadTargetImage(path, expected_width, expected_height, TargetColorSpace::kFromFile);
}

Image ReadTargetImage(const std::string& path, int expected_width, int expected_height, TargetColorSpace space) {
  CHECK_GE(expected_width, 0);
  CHECK_GE(expected_height, 0);
  const RawImage raw = ReadRaw(path);
  const Image& src = raw.image;
  CheckSize(path, src, expected_width, expected_height);

  // Which channels make the luminance, with which weights.
  std::vector<std::pair<int, double>> terms;
  const int y = FindChannel(src.channels, "Y");
  const int r = FindChannel(src.channels, "R"), g = FindChannel(src.channels, "G"),
            b = FindChannel(src.channels, "B");
  if (y >= 0) {
    terms = {{y, 1.0}};
  } else if (r >= 0 && g >= 0 && b >= 0) {
    terms = {{r, 0.2126}, {g, 0.7152}, {b, 0.0722}};
  } else if (src.num_channels() >= 3) {
    terms = {{0, 0.2126}, {1, 0.7152}, {2, 0.0722}};
  } else {
    terms = {{0, 1.0}};
  }

  const auto decode = LinearDecoder(raw, space);
  if (!decode) {
    Fail(path, "its integer values declare no colour space (\"" + raw.color_space +
                   "\"): say \"color_space\": \"srgb\" or \"linear\" in its view");
  }
  Image lum(src.width, src.height, {"Y"});
  for (int py = 0; py < src.height; ++py) {
    for (int px = 0; px < src.width; ++px) {
      double sum = 0.0;
      for (const auto& [c, weight] : terms) {
        const float v = src.at(px, py, c);
        if (!std::isfinite(v) || v < 0.0f) {
          std::ostringstream what;
          what << "pixel (" << px << ", " << py << ") channel \"" << src.channels[c] << "\" is "
               << (std::isnan(v) ? "NaN" : std::isinf(v) ? "infinite" : "negative (" + std::to_string(v) + ")");
          Fail(path, what.str());
        }
        sum += weight * (*decode)(v);
      }
      lum.at(px, py) = static_cast<float>(sum);
    }
  }
  return lum;
}

std::vector<bool> ReadMask(const std::string& path, int expected_width, int expected_height) {
  const RawImage raw = ReadRaw(path);
  CheckSize(path, raw.image, expected_width, expected_height);
  std::vector<bool> mask(size_t(raw.image.width) * raw.image.height);
  for (int py = 0; py < raw.image.height; ++py) {
    for (int px = 0; px < raw.image.width; ++px) mask[size_t(py) * raw.image.width + px] = raw.image.at(px, py, 0) != 0.0f;
  }
  if (std::find(mask.begin(), mask.end(), true) == mask.end()) Fail(path, "the mask has no nonzero pixel");
  return mask;
}

}  // namespace hairceres
