// Shared helpers of the end-to-end CLI tests: run the built smactl binary (SMACTL_BIN) in a fresh
// per-test directory and read what it wrote. Every CLI test file uses this header; add helpers
// here rather than repeating them in a test file.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#ifndef SMACTL_BIN
#error "SMACTL_BIN (path of the smactl binary) must be defined by the build"
#endif

namespace smactl::cli_test {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string out, err;
};

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << "cannot write " << p;
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// A fresh directory per test (kept when the test fails), and `smactl(args)` run inside it.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smactl_cli_" + std::string(info->test_suite_name()) + "_" + std::to_string(::getpid())) /
           info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    if (!HasFailure()) {
      fs::remove_all(dir_, ec);
      fs::remove(dir_.parent_path(), ec);
    } else {
      std::cerr << "kept " << dir_ << " for inspection\n";
    }
  }
  fs::path path(const std::string& name) const { return dir_ / name; }
  std::string qpath(const std::string& name) const { return quote(path(name).string()); }
  /// Runs `smactl <args>` (args already quoted as needed) with stdout and stderr captured; `env`,
  /// if given, is `VAR=value ...` set for that run only.
  Result smactl(const std::string& args, const std::string& env = "") const {
    const fs::path out = path("stdout.txt"), err = path("stderr.txt");
    const std::string cmd = (env.empty() ? "" : "env " + env + " ") + quote(SMACTL_BIN) + " " +
                            args + " > " + quote(out.string()) + " 2> " + quote(err.string()) +
                            " < /dev/null";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
  }
  fs::path dir_;
};

}  // namespace smactl::cli_test

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "text:\n" << (haystack)
