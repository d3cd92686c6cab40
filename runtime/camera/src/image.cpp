#include <smactl/runtime/camera/geometry.hpp>
#include <smactl/runtime/camera/image.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#ifdef SMACTL_CAMERA_HAVE_PNG
#include <png.h>
#endif

namespace smactl::runtime::camera {

bool png_supported() {
#ifdef SMACTL_CAMERA_HAVE_PNG
  return true;
#else
  return false;
#endif
}

namespace {

/// A cursor over a PGM header: whitespace and '#' comments between fields (Netpbm rules).
struct PgmCursor {
  const std::uint8_t* p;
  const std::uint8_t* end;
  const std::string& source;
  GreyImage& out;

  void skip() {
    while (p < end) {
      if (*p == '#') {
        const std::uint8_t* line = p + 1;
        while (p < end && *p != '\n') ++p;
        comment(line, p);
      } else if (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') {
        ++p;
      } else {
        break;
      }
    }
  }
  // "# time_s: 1.25" carries the frame's time (written by write_pgm)
  void comment(const std::uint8_t* b, const std::uint8_t* e) {
    static constexpr char key[] = "time_s:";
    while (b < e && *b == ' ') ++b;
    const std::size_t n = sizeof(key) - 1;
    if (static_cast<std::size_t>(e - b) <= n || std::memcmp(b, key, n) != 0) return;
    char buf[64];
    const std::size_t len = std::min<std::size_t>(static_cast<std::size_t>(e - b) - n, sizeof(buf) - 1);
    std::memcpy(buf, b + n, len);
    buf[len] = 0;
    char* stop = nullptr;
    const double t = std::strtod(buf, &stop);
    if (stop != buf && std::isfinite(t)) out.time_s = t;
  }
  long integer(const char* field, long lo, long hi) {
    skip();
    long v = 0;
    int digits = 0;
    while (p < end && *p >= '0' && *p <= '9' && digits < 10) {
      v = v * 10 + (*p - '0');
      ++p;
      ++digits;
    }
    if (digits == 0) {
      throw CameraError(source + ": PGM header: expected the " + std::string(field) +
                        " (a number), found " + (p < end ? "'" + std::string(1, static_cast<char>(*p)) + "'" : "the end of the file"));
    }
    if (v < lo || v > hi) {
      throw CameraError(source + ": PGM header: " + field + " " + std::to_string(v) +
                        " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" +
                        (std::strcmp(field, "maxval") == 0 ? " (8-bit grey images only)" : ""));
    }
    return v;
  }
};

}  // namespace

void parse_pgm(const std::uint8_t* data, std::size_t size, const std::string& source,
               GreyImage& out) {
  if (size < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2')) {
    throw CameraError(source + ": not a PGM file (expected the magic 'P5' or 'P2')");
  }
  const bool binary = data[1] == '5';
  out.time_s = std::numeric_limits<double>::quiet_NaN();
  PgmCursor c{data + 2, data + size, source, out};
  const long w = c.integer("width", 1, 1 << 15), h = c.integer("height", 1, 1 << 15);
  const long maxval = c.integer("maxval", 1, 255);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (out.width != w || out.height != h || out.pixels.size() != n) {
    out.width = static_cast<int>(w);
    out.height = static_cast<int>(h);
    out.pixels.resize(n);
  }
  const auto scale = [maxval](long v) {
    return static_cast<std::uint8_t>(maxval == 255 ? v : (v * 255 + maxval / 2) / maxval);
  };
  if (binary) {
    if (c.p >= c.end) throw CameraError(source + ": PGM: no pixel data after the header");
    ++c.p;  // exactly one whitespace byte ends the header
    if (static_cast<std::size_t>(c.end - c.p) < n) {
      throw CameraError(source + ": PGM: truncated: " + std::to_string(w) + " x " +
                        std::to_string(h) + " needs " + std::to_string(n) + " pixel bytes, the file has " +
                        std::to_string(c.end - c.p));
    }
    if (maxval == 255) {
      std::memcpy(out.pixels.data(), c.p, n);
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        if (c.p[i] > maxval) {
          throw CameraError(source + ": PGM: pixel " + std::to_string(i) + " has value " +
                            std::to_string(c.p[i]) + " above maxval " + std::to_string(maxval));
        }
        out.pixels[i] = scale(c.p[i]);
      }
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const long v = c.integer("pixel value", 0, maxval);
      out.pixels[i] = scale(v);
    }
  }
}

namespace {

std::vector<std::uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CameraError(path + ": cannot open image file: " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

}  // namespace

GreyImage read_image(const std::string& path) {
  const std::vector<std::uint8_t> bytes = slurp(path);
  GreyImage img;
  static constexpr std::uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), png_sig, 8) == 0) {
#ifdef SMACTL_CAMERA_HAVE_PNG
    png_image pi;
    std::memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&pi, bytes.data(), bytes.size())) {
      throw CameraError(path + ": PNG: " + pi.message);
    }
    pi.format = PNG_FORMAT_GRAY;  // colour is converted to grey by libpng
    img = GreyImage(static_cast<int>(pi.width), static_cast<int>(pi.height));
    if (!png_image_finish_read(&pi, nullptr, img.pixels.data(), 0, nullptr)) {
      const std::string msg = pi.message;
      png_image_free(&pi);
      throw CameraError(path + ": PNG: " + msg);
    }
    return img;
#else
    throw CameraError(path + ": PNG files are not supported by this build (libpng was not found); "
                      "convert to PGM");
#endif
  }
  parse_pgm(bytes.data(), bytes.size(), path, img);
  return img;
}

void write_pgm(const std::string& path, const GreyImage& img) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw CameraError(path + ": cannot write image file: " + std::strerror(errno));
  out << "P5\n";
  if (std::isfinite(img.time_s)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "# time_s: %.17g\n", img.time_s);
    out << buf;
  }
  out << img.width << " " << img.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(img.pixels.data()),
            static_cast<std::streamsize>(img.pixels.size()));
  if (!out) throw CameraError(path + ": write failed");
}

void write_png(const std::string& path, const GreyImage& img) {
#ifdef SMACTL_CAMERA_HAVE_PNG
  png_image pi;
  std::memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  pi.width = static_cast<png_uint_32>(img.width);
  pi.height = static_cast<png_uint_32>(img.height);
  pi.format = PNG_FORMAT_GRAY;
  if (!png_image_write_to_file(&pi, path.c_str(), 0, img.pixels.data(), 0, nullptr)) {
    throw CameraError(path + ": PNG: " + pi.message);
  }
#else
  throw CameraError(path + ": PNG files are not supported by this build (libpng was not found)");
#endif
}

}  // namespace smactl::runtime::camera
