// Log sinks: the run-log CSV of docs/formats.md ('# key: value' metadata, one header row, numbers in
// shortest round-trip form, safety events as '# event: ...' lines at the point they happened),
// and an in-memory sink for tests and tuning.
#pragma once

#include <smactl/runtime/loop.hpp>

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace smactl::runtime {

class CsvLogSink final : public LogSink {
 public:
  /// Opens `path` for writing now (throws std::runtime_error naming it if it cannot).
  CsvLogSink(const std::string& path, std::vector<std::pair<std::string, std::string>> metadata);
  ~CsvLogSink() override;
  void begin(const std::vector<std::string>& columns,
             const std::vector<std::pair<std::string, std::string>>& metadata) override;
  void row(std::span<const double> values) override;
  void event(const std::string& text) override;
  bool flush() override;  ///< fflush; false once a write or a flush has failed
  bool durable() const override { return true; }
  void end() override;    ///< fflush, fsync, fclose
  /// False if a write, a flush or the final sync failed (the message says which file).
  bool ok() const { return ok_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::pair<std::string, std::string>> metadata_;
  std::FILE* f_ = nullptr;
  bool ok_ = true;
};

class MemoryLogSink final : public LogSink {
 public:
  void begin(const std::vector<std::string>& columns,
             const std::vector<std::pair<std::string, std::string>>& metadata) override {
    this->columns = columns;
    this->metadata = metadata;
  }
  void row(std::span<const double> v) override { rows.emplace_back(v.begin(), v.end()); }
  void event(const std::string& text) override { events.push_back(text); }
  void end() override { ended = true; }

  std::vector<std::string> columns;
  std::vector<std::pair<std::string, std::string>> metadata;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> events;
  bool ended = false;
};

/// Both sinks get everything (the CSV file and a copy in memory for a summary).
class TeeLogSink final : public LogSink {
 public:
  TeeLogSink(LogSink& a, LogSink& b) : a_(a), b_(b) {}
  void begin(const std::vector<std::string>& columns,
             const std::vector<std::pair<std::string, std::string>>& metadata) override {
    a_.begin(columns, metadata);
    b_.begin(columns, metadata);
  }
  void row(std::span<const double> v) override {
    a_.row(v);
    b_.row(v);
  }
  void event(const std::string& text) override {
    a_.event(text);
    b_.event(text);
  }
  bool flush() override {
    const bool fa = a_.flush();
    return b_.flush() && fa;
  }
  bool durable() const override { return a_.durable() || b_.durable(); }
  void end() override {
    a_.end();
    b_.end();
  }

 private:
  LogSink &a_, &b_;
};

/// Shortest text that reads back to the same double (std::to_chars).
std::string format_double(double v);

}  // namespace smactl::runtime
