#include <smactl/runtime/camera/source.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace smactl::runtime::camera {

namespace fs = std::filesystem;

namespace {

bool is_frame_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".pgm" || ext == ".png";
}

/// Reads a whole file into buf (sized to the largest frame by the constructor): no allocation.
bool read_file(const std::string& path, std::vector<std::uint8_t>& buf, std::size_t& size,
               std::string& error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  size = 0;
  while (size < buf.size()) {
    const ssize_t n = ::read(fd, buf.data() + size, buf.size() - size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      error = path + ": read failed: " + std::strerror(errno);
      ::close(fd);
      return false;
    }
    if (n == 0) break;
    size += static_cast<std::size_t>(n);
  }
  std::uint8_t extra;
  const bool longer = size == buf.size() && ::read(fd, &extra, 1) == 1;
  ::close(fd);
  if (longer) {
    error = path + ": the file grew after the directory was listed";
    return false;
  }
  return true;
}

bool is_png(const std::uint8_t* d, std::size_t n) {
  static constexpr std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return n >= 8 && std::memcmp(d, sig, 8) == 0;
}

}  // namespace

DirectorySource::DirectorySource(const std::string& directory) : dir_(directory) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) {
    throw CameraError(directory + ": not a directory of frames (expected *.pgm or *.png files)");
  }
  std::uintmax_t largest = 0;
  for (const auto& e : fs::directory_iterator(directory)) {
    if (!e.is_regular_file() || !is_frame_file(e.path())) continue;
    files_.push_back(e.path().string());
    largest = std::max(largest, e.file_size());
  }
  if (files_.empty()) throw CameraError(directory + ": no *.pgm or *.png frames in the directory");
  std::sort(files_.begin(), files_.end());
  buffer_.resize(static_cast<std::size_t>(largest));
  const GreyImage first = read_image(files_.front());  // throws naming the file
  width_ = first.width;
  height_ = first.height;
  png_ = std::make_unique<PngDecoder>(width_);
}

SourceStatus DirectorySource::next(GreyImage& out) {
  if (next_ >= files_.size()) return SourceStatus::end_of_stream;
  const std::string& path = files_[next_++];
  std::size_t size = 0;
  if (!read_file(path, buffer_, size, error_)) return SourceStatus::error;
  try {
    if (is_png(buffer_.data(), size)) {
      if (out.width != width_ || out.height != height_) {
        error_ = path + ": the output image is not the directory's frame size";
        return SourceStatus::error;
      }
      if (!png_->decode(buffer_.data(), size, out)) {
        error_ = path + ": " + png_->error();  // the run stops here: allocating the message is fine
        return SourceStatus::error;
      }
    } else {
      parse_pgm(buffer_.data(), size, path, out);
    }
  } catch (const CameraError& e) {
    error_ = e.what();
    return SourceStatus::error;
  }
  if (out.width != width_ || out.height != height_) {
    error_ = path + ": frame is " + std::to_string(out.width) + " x " + std::to_string(out.height) +
             ", the directory's first frame " + std::to_string(width_) + " x " + std::to_string(height_);
    return SourceStatus::error;
  }
  return SourceStatus::ok;
}

SyntheticSource::SyntheticSource(const CameraGeometry& g, const RenderOptions& o) : renderer_(g, o) {}

void SyntheticSource::set_shape(std::span<const double> curvature_per_m, double time_s) {
  if (curvature_per_m.size() != kBeams) {
    throw std::invalid_argument("SyntheticSource::set_shape: expected 4 curvatures, got " +
                                std::to_string(curvature_per_m.size()));
  }
  std::copy(curvature_per_m.begin(), curvature_per_m.end(), psi_.begin());
  time_s_ = time_s;
}

SourceStatus SyntheticSource::next(GreyImage& out) {
  renderer_.render_curvatures(psi_, out);
  out.time_s = time_s_;
  return SourceStatus::ok;
}

std::unique_ptr<ImageSource> open_source(const std::string& spec, const CameraGeometry& g) {
  if (spec.rfind("/dev/", 0) == 0) return std::make_unique<V4L2Source>(spec, g.width_px, g.height_px);
  return std::make_unique<DirectorySource>(spec);
}

}  // namespace smactl::runtime::camera
