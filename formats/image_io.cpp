#include "formats/image_io.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <vector>

#include <png.h>

#include "formats/atomic_file.h"

namespace xiray {

namespace {

uint8_t quantise(float v) {
  if (!(v > 0.0f)) return 0;
  if (v >= 1.0f) return 255;
  return static_cast<uint8_t>(std::lround(v * 255.0f));
}

std::string lowerExtension(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

Status writePng(const std::filesystem::path& path, const Image& image) {
  if (image.empty()) return Error{"cannot write '" + path.string() + "': the image is empty"};
  std::vector<uint8_t> bytes(image.pixelCount() * 4);
  for (size_t i = 0; i < image.pixelCount(); ++i) {
    const Rgba& p = image.pixels()[i];
    bytes[4 * i + 0] = quantise(p.r);
    bytes[4 * i + 1] = quantise(p.g);
    bytes[4 * i + 2] = quantise(p.b);
    bytes[4 * i + 3] = quantise(p.a);
  }
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width());
  png.height = static_cast<png_uint_32>(image.height());
  png.format = PNG_FORMAT_RGBA;
  AtomicFile file(path);
  if (!png_image_write_to_file(&png, file.temporaryPath().c_str(), 0, bytes.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return Error{"cannot write PNG '" + path.string() + "': " + message};
  }
  return file.commit();
}

Result<Image> readPng(const std::filesystem::path& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    const std::string message = png.message;
    png_image_free(&png);
    return Error{"cannot read PNG '" + path.string() + "': " + message};
  }
  png.format = PNG_FORMAT_RGBA;
  std::vector<uint8_t> bytes(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, bytes.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return Error{"cannot read PNG '" + path.string() + "': " + message};
  }
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  for (size_t i = 0; i < image.pixelCount(); ++i) {
    Rgba& p = image.pixels()[i];
    p.r = bytes[4 * i + 0] / 255.0f;
    p.g = bytes[4 * i + 1] / 255.0f;
    p.b = bytes[4 * i + 2] / 255.0f;
    p.a = bytes[4 * i + 3] / 255.0f;
  }
  png_image_free(&png);
  return image;
}

Status writePfm(const std::filesystem::path& path, const Image& image) {
  if (image.empty()) return Error{"cannot write '" + path.string() + "': the image is empty"};
  std::string out = "PF\n" + std::to_string(image.width()) + " " +
                    std::to_string(image.height()) + "\n-1.0\n";
  const size_t header = out.size();
  out.resize(header + image.pixelCount() * 3 * sizeof(float));
  char* data = out.data() + header;
  for (int y = image.height() - 1; y >= 0; --y) {
    for (int x = 0; x < image.width(); ++x) {
      const Rgba& p = image.at(x, y);
      for (float v : {p.r, p.g, p.b}) {
        uint32_t bits = std::bit_cast<uint32_t>(v);
        if constexpr (std::endian::native == std::endian::big) bits = __builtin_bswap32(bits);
        std::memcpy(data, &bits, 4);
        data += 4;
      }
    }
  }
  return writeFileAtomically(path, out);
}

Result<Image> readPfm(const std::filesystem::path& path) {
  auto contents = readFile(path);
  if (!contents) return Error{contents.error()};
  const std::string& s = *contents;
  const std::string where = "PFM '" + path.string() + "': ";
  // Header: three whitespace-separated tokens after the magic, then exactly one whitespace.
  size_t pos = 0;
  auto token = [&](std::string& t) {
    while (pos < s.size() && std::isspace(static_cast<unsigned char>(s[pos]))) ++pos;
    const size_t start = pos;
    while (pos < s.size() && !std::isspace(static_cast<unsigned char>(s[pos]))) ++pos;
    t = s.substr(start, pos - start);
    return !t.empty();
  };
  std::string magic, ws, hs, scales;
  if (!token(magic) || (magic != "PF" && magic != "Pf"))
    return Error{where + "expected the magic 'PF' or 'Pf', found '" + magic.substr(0, 8) + "'"};
  if (!token(ws) || !token(hs) || !token(scales))
    return Error{where + "expected a header 'W H SCALE', found the end of the file"};
  int width = 0, height = 0;
  double scale = 0.0;
  try {
    size_t used = 0;
    width = std::stoi(ws, &used);
    if (used != ws.size()) throw std::invalid_argument(ws);
    height = std::stoi(hs, &used);
    if (used != hs.size()) throw std::invalid_argument(hs);
    scale = std::stod(scales, &used);
    if (used != scales.size()) throw std::invalid_argument(scales);
  } catch (const std::exception&) {
    return Error{where + "expected integers W H and a scale, found '" + ws + " " + hs + " " +
                 scales + "'"};
  }
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536 || scale == 0.0 ||
      !std::isfinite(scale))
    return Error{where + "expected 0 < W, H <= 65536 and a non-zero scale, found " + ws + " " +
                 hs + " " + scales};
  if (pos >= s.size()) return Error{where + "expected pixel data, found the end of the file"};
  ++pos;  // the single whitespace byte after the scale
  const int channels = magic == "PF" ? 3 : 1;
  const size_t expected = static_cast<size_t>(width) * height * channels * sizeof(float);
  if (s.size() - pos != expected) {
    std::ostringstream m;
    m << where << "expected " << expected << " bytes of pixel data for " << width << "×" << height
      << ", found " << s.size() - pos;
    return Error{m.str()};
  }
  const bool fileLittle = scale < 0.0;
  const bool swap = fileLittle != (std::endian::native == std::endian::little);
  Image image(width, height);
  const char* data = s.data() + pos;
  for (int y = height - 1; y >= 0; --y) {
    for (int x = 0; x < width; ++x) {
      float v[3];
      for (int c = 0; c < channels; ++c) {
        uint32_t bits;
        std::memcpy(&bits, data, 4);
        data += 4;
        if (swap) bits = __builtin_bswap32(bits);
        v[c] = std::bit_cast<float>(bits);
      }
      if (channels == 1) v[1] = v[2] = v[0];
      image.at(x, y) = {v[0], v[1], v[2], 1.0f};
    }
  }
  return image;
}

Status writeImage(const std::filesystem::path& path, const Image& image) {
  const std::string e = lowerExtension(path);
  if (e == ".png") return writePng(path, image);
  if (e == ".pfm") return writePfm(path, image);
  return Error{"cannot write '" + path.string() + "': expected the extension .png or .pfm, found '" +
               e + "'"};
}

Result<Image> readImage(const std::filesystem::path& path) {
  const std::string e = lowerExtension(path);
  if (e == ".png") return readPng(path);
  if (e == ".pfm") return readPfm(path);
  return Error{"cannot read '" + path.string() + "': expected the extension .png or .pfm, found '" +
               e + "'"};
}

}  // namespace xiray
