// Strict reading of user input, shared by every parser (schedule and log CSV, rig and material
// YAML, command-line values, the rig-sim protocol): one number parser that takes the whole text
// or nothing, one file reader that refuses what is not a regular file or is too large, and one
// escaping of untrusted bytes before they go into an error message. Header-only, C++ library only,
// so that the runtime core can use it without linking anything.
#pragma once

#include <sys/stat.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

namespace smactl::input {

/// Size limits of input files (docs/formats.md). YAML files (rig, material) are a few kB; a
/// schedule or log at 1 kHz for an hour is about 150 MB.
inline constexpr std::uintmax_t kMaxYamlBytes = std::uintmax_t{1} << 20;   // 1 MiB
inline constexpr std::uintmax_t kMaxCsvBytes = std::uintmax_t{256} << 20;  // 256 MiB

/// Untrusted text for a message: printable ASCII as is, every other byte (NUL, control, binary,
/// non-ASCII) as \xNN, at most max_chars characters of the input (then "...").
inline std::string escape(std::string_view s, std::size_t max_chars = 80) {
  std::string out;
  const std::size_t n = s.size() < max_chars ? s.size() : max_chars;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      char b[5];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      out += b;
    }
  }
  if (n < s.size()) out += "...";
  return out;
}

enum class NumberError { none, empty, not_a_number, overflow, underflow, not_finite };

struct Number {
  double value = 0;
  NumberError error = NumberError::none;
  explicit operator bool() const { return error == NumberError::none; }
};

/// The whole of `s` as a finite decimal number ("1.5", "-2e-3", "+4"): no surrounding spaces, no
/// trailing characters ("20abc"), no hexadecimal, no inf or nan. A magnitude beyond the double
/// range is `overflow`, a non-zero one that rounds to zero (1e-400) `underflow`.
inline Number parse_number(std::string_view s) {
  Number r;
  if (s.empty()) {
    r.error = NumberError::empty;
    return r;
  }
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+' && s.size() > 1 && s[1] != '-' && s[1] != '+') ++b;  // from_chars takes no '+'
  const auto res = std::from_chars(b, e, r.value, std::chars_format::general);
  if (res.ec == std::errc::result_out_of_range && res.ptr == e) {
    // from_chars says out of range both ways: the digits tell which (strtod on a bounded copy)
    const std::string copy(b, e);
    const double v = std::strtod(copy.c_str(), nullptr);
    r.error = std::abs(v) > 1 ? NumberError::overflow : NumberError::underflow;
    return r;
  }
  if (res.ec != std::errc() || res.ptr != e) {
    // YAML's .nan and .inf spell non-finite numbers: say so rather than "not a number"
    std::string word(b + (*b == '-' ? 1 : 0), e);
    for (char& c : word) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    const bool non_finite = word == ".nan" || word == ".inf" || word == "infinity";
    r.error = non_finite ? NumberError::not_finite : NumberError::not_a_number;
    return r;
  }
  if (!std::isfinite(r.value)) r.error = NumberError::not_finite;  // "inf", "nan"
  return r;
}

/// "'20abc' is not a number", "'1e-400' is out of range (...)": the reason, value escaped.
inline std::string number_problem(std::string_view s, NumberError e) {
  const std::string q = "'" + escape(s) + "'";
  switch (e) {
    case NumberError::none:
      return q + " is a number";
    case NumberError::empty:
      return "empty value (expected a number)";
    case NumberError::not_a_number:
      return q + " is not a number";
    case NumberError::overflow:
      return q + " is out of range (its magnitude exceeds the largest double, 1.8e308)";
    case NumberError::underflow:
      return q +
             " is out of range (underflow: non-zero but smaller in magnitude than 1e-308; write 0 "
             "for zero)";
    case NumberError::not_finite:
      return q + " is not a finite number";
  }
  return q;
}

/// The whole of `s` as a decimal integer in [lo, hi]; false when it is not one or out of bounds.
inline bool parse_integer(std::string_view s, std::int64_t& out, std::int64_t lo, std::int64_t hi) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+' && s.size() > 1 && s[1] != '-') ++b;
  std::int64_t v = 0;
  const auto res = std::from_chars(b, e, v, 10);
  if (res.ec != std::errc() || res.ptr != e || v < lo || v > hi) return false;
  out = v;
  return true;
}

/// The contents of a regular file of at most max_bytes. Throws Error (constructed from a string)
/// "PATH: cannot open file (<what>): reason", "PATH: not a regular file ..." or "PATH: N bytes, above the limit".
template <class Error>
std::string read_file(const std::string& path, std::uintmax_t max_bytes, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw Error(escape(path, 400) + ": cannot open file (" + what + "): " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    throw Error(escape(path, 400) +
                ": not a regular file (a device, FIFO, socket or directory): refused as " + what);
  }
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    throw Error(escape(path, 400) + ": " + std::to_string(st.st_size) +
                " bytes, above the limit of " + std::to_string(max_bytes) + " bytes for a " + what);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(escape(path, 400) + ": cannot open file (" + what + ")");
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw Error(escape(path, 400) + ": read error in " + what);
  // a file that grew since stat: what is beyond its size then is not read (the limit holds)
  return text;
}

}  // namespace smactl::input
