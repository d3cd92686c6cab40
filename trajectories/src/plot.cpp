#include <smactl/trajectories/plot.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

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

bool plot_against_time(const std::string& csv_path, const std::string& base,
                       const std::string& title, const std::string& left_label,
                       const std::string& right_label, double right_max,
                       const std::vector<PlotSeries>& series) {
  std::ostringstream gp;
  const double top = right_max > 0 ? right_max : 1.0;
  gp << "set datafile separator ','\nset key outside bottom center horizontal\n"
     << "set title " << gp_quote(title) << "\nset xlabel 'time (s)'\nset ylabel "
     << gp_quote(left_label) << "\nset y2label " << gp_quote(right_label)
     << "\nset ytics nomirror\nset y2tics\nset grid\n"
     << "set y2range [" << -0.05 * top << ":" << 1.15 * top << "]\n";
  std::string plot = "plot ";
  const std::string data = gp_quote(csv_path);
  for (std::size_t i = 0; i < series.size(); ++i) {
    const PlotSeries& p = series[i];
    plot += (i ? ", " : "") + data + " skip 1 using 1:" + std::to_string(p.column) +
            (p.right_axis ? " axes x1y2 with steps lw 1.2"
             : p.points   ? " with points pt 7 ps 0.3"
                          : " with lines lw 1.5") +
            (p.colour.empty() ? "" : " lc rgb '" + p.colour + "'") + " title " + gp_quote(p.title);
  }
  return run_gnuplot(gp.str() + png_and_svg(base, plot, 900, 600), base + ".gp");
}

}  // namespace smactl::trajectories
