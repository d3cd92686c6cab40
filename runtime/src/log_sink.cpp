#include <smactl/runtime/log_sink.hpp>

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace smactl::runtime {

std::string format_double(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

CsvLogSink::CsvLogSink(const std::string& path, std::vector<std::pair<std::string, std::string>> metadata)
    : path_(path), metadata_(std::move(metadata)) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw std::runtime_error(path + ": cannot write the run log (" + std::strerror(errno) + ")");
}

CsvLogSink::~CsvLogSink() {
  if (f_) std::fclose(f_);
}

void CsvLogSink::begin(const std::vector<std::string>& columns,
                       const std::vector<std::pair<std::string, std::string>>& metadata) {
  for (const auto& kv : metadata_) std::fprintf(f_, "# %s: %s\n", kv.first.c_str(), kv.second.c_str());
  for (const auto& kv : metadata) std::fprintf(f_, "# %s: %s\n", kv.first.c_str(), kv.second.c_str());
  for (std::size_t i = 0; i < columns.size(); ++i) {
    std::fprintf(f_, "%s%s", i ? "," : "", columns[i].c_str());
  }
  std::fputc('\n', f_);
}

void CsvLogSink::row(std::span<const double> values) {
  char buf[64];
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) std::fputc(',', f_);
    const auto res = std::to_chars(buf, buf + sizeof buf, values[i]);
    std::fwrite(buf, 1, static_cast<std::size_t>(res.ptr - buf), f_);
  }
  std::fputc('\n', f_);
}

void CsvLogSink::event(const std::string& text) { std::fprintf(f_, "# event: %s\n", text.c_str()); }

bool CsvLogSink::flush() {
  if (!f_) return ok_;
  if (std::ferror(f_) || std::fflush(f_) != 0) ok_ = false;
  return ok_;
}

void CsvLogSink::end() {
  if (!f_) return;
  if (std::ferror(f_) || std::fflush(f_) != 0) ok_ = false;
  // on disk, not only in the page cache: a power cut after the run keeps the log (a pipe or a
  // character device cannot be synced and needs not be)
  if (::fsync(fileno(f_)) != 0 && errno != EINVAL && errno != EROFS) ok_ = false;
  if (std::fclose(f_) != 0) ok_ = false;
  f_ = nullptr;
}

}  // namespace smactl::runtime
