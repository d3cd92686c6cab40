#include <smactl/trajectories/plot.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace smactl::trajectories {

std::string gnuplot_program() {
  const char* env = std::getenv("SMACTL_GNUPLOT");
  return env && *env ? env : "gnuplot";
}

std::string sh_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string gp_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

bool have_gnuplot() {
  return std::system(("command -v " + sh_quote(gnuplot_program()) + " > /dev/null 2>&1").c_str()) ==
         0;
}

bool run_gnuplot(const std::string& script, const std::string& script_path) {
  {
    std::ofstream out(script_path, std::ios::binary);
    if (!out) return false;
    out << script;
    if (!out) return false;
  }
  const std::string cmd =
      sh_quote(gnuplot_program()) + " " + sh_quote(script_path) + " > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return false;
  std::error_code ec;
  std::filesystem::remove(script_path, ec);
  return true;
}

std::string png_and_svg(const std::string& base, const std::string& plot_command, int width,
                        int height) {
  const std::string size = " size " + std::to_string(width) + "," + std::to_string(height);
  return "set terminal pngcairo" + size + " noenhanced\nset output " + gp_quote(base + ".png") +
         "\n" + plot_command + "\nset terminal svg" + size + " noenhanced\nset output " +
         gp_quote(base + ".svg") + "\n" + plot_command + "\nunset output\n";
}

}  // namespace smactl::trajectories
