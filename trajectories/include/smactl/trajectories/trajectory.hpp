// Desired motions (docs/trajectories.md): a table of `time_s` and one column per output
// whose name carries its unit (q_mm; phi1_rad, phi2_rad; x_mm, y_mm; curvature_per_m;
// curvature1_per_m .. curvature4_per_m; a known finger tip load tip_force_x_N, tip_force_y_N).
// Generators for the thesis's trajectories: periodic waves (§3.2.2, §4.7.1, §5.6), holds, ramps
// and smooth multi-segment profiles, the finger-tip circle (4.12), the loaded finger (4.14-4.15)
// and the frame shape sets of Table 5.10; central-difference and exact derivatives (the inverse
// model needs the desired rates).
//
// Values are kept in the unit their column names (q_mm in mm, phi1_rad in rad); `si_per_unit`
// converts. Time in s.
#pragma once

#include <smactl/models/finger.hpp>
#include <smactl/trajectories/csv.hpp>

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace smactl::trajectories {

/// A user-facing error in a trajectory or in a generator's parameters: what() names the
/// parameter, column or time, the bad value and what was expected. (Errors in a trajectory
/// file are CsvError with FILE:LINE:COLUMN.)
class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Desired outputs over time. values[c][row] is column `columns[c]` at time_s[row], in the unit
/// the column's name carries.
struct Trajectory {
  std::vector<double> time_s;
  std::vector<std::string> columns;             ///< output columns (time_s is not among them)
  std::vector<std::vector<double>> values;      ///< values[c][row]
  std::map<std::string, std::string> metadata;  ///< '# key: value' lines of the file
  std::string source;                           ///< file it came from ("" if generated)

  std::size_t rows() const { return time_s.size(); }
  /// Index of an output column, or nullopt.
  std::optional<std::size_t> find(const std::string& column) const;
  /// Index of an output column that must exist; throws TrajectoryError naming the columns
  /// there are.
  std::size_t require(const std::string& column) const;
  /// The values of a column that must exist (require()).
  const std::vector<double>& column(const std::string& name) const;
  /// Appends a column; throws TrajectoryError if the name is taken or the length differs from
  /// time_s.
  void add_column(const std::string& name, std::vector<double> column_values);
  /// Mean spacing (t_last - t_first) / (rows - 1), s: the sample period of a uniform grid.
  /// Throws TrajectoryError with fewer than two rows.
  double sample_period_s() const;
  /// t_last - t_first, s (0 for one row).
  double duration_s() const;
};

/// Checks a trajectory: at least one row and one output column, one value per time in every
/// column, every number finite, time strictly increasing, and the output columns valid
/// (check_output_columns). Throws TrajectoryError naming the column and row.
void check_trajectory(const Trajectory& t);

/// The output columns a trajectory may have.
const std::vector<std::string>& known_output_columns();
/// SI value per value in the column's unit (q_mm: 1e-3, phi1_rad: 1, tip_force_y_N: 1);
/// throws TrajectoryError for an unknown column.
double si_per_unit(const std::string& column);
/// Checks a set of output columns: each is known (an unknown one, or a known quantity with a
/// wrong unit, is refused by name), no duplicates, all of one rig family (translational q;
/// finger joints/tip/tip force; beam; frame), and complete: phi1 with phi2, x with y,
/// tip_force_x with tip_force_y, a tip force only with finger joints or tip, all four frame
/// curvatures. Returns "" if valid, else the message; `bad` is set to the index of the column
/// the message is about.
std::string output_columns_problem(const std::vector<std::string>& columns, std::size_t& bad);
/// Throws TrajectoryError with output_columns_problem's message.
void check_output_columns(const std::vector<std::string>& columns);

// --------------------------------------------------------------------------- files

/// Parses trajectory CSV text. Errors are CsvError "SOURCE:LINE:COLUMN: ...": those of
/// parse_csv, a missing time_s, an unknown or incomplete set of output columns (named), no data
/// rows, and a time that does not increase (the line and its time_s cell). Metadata lines are
/// kept in Trajectory::metadata.
Trajectory parse_trajectory(const std::string& text, const std::string& source);
Trajectory read_trajectory_file(const std::string& path);
/// Writes metadata lines (t.metadata, overridden by `metadata`), the header time_s,<columns>
/// and one row per time, numbers in shortest round-trip form. Checks the trajectory first.
void write_trajectory(std::ostream& os, const Trajectory& t,
                      const std::map<std::string, std::string>& metadata = {});

// --------------------------------------------------------------------------- waveforms

/// A desired value as a function of time, with its exact time derivative.
class Waveform {
 public:
  using Function = std::function<double(double)>;
  Waveform(std::string description, Function value, Function derivative);
  /// y(t), in the output column's unit.
  double value(double t_s) const { return value_(t_s); }
  double operator()(double t_s) const { return value_(t_s); }
  /// dy/dt (t), in the column's unit per s. At a corner: the slope of the piece that starts at
  /// t; at a jump (block): 0, the jump itself is not represented.
  double derivative(double t_s) const { return derivative_(t_s); }
  const std::string& description() const { return description_; }

 private:
  std::string description_;
  Function value_, derivative_;
};

/// A periodic wave. Phase convention: the cycle position is s = frac(t / T + phase / (2 pi));
/// at s = 0 a sinusoid and a sawtooth are at the offset going up, a block is at
/// offset + amplitude. All three reach their maximum offset + amplitude in the first half
/// cycle and their minimum offset - amplitude in the second. A negative amplitude mirrors the
/// wave about the offset.
struct WaveParameters {
  double amplitude = 1.0;  ///< in the column's unit (mm for q_mm, rad, 1/m), finite
  double offset = 0.0;     ///< mean value, in the column's unit, finite
  double period_s = 10.0;  ///< T > 0
  double phase_rad = 0.0;  ///< advances the wave by phase / (2 pi) of a period, finite
};

/// y = offset + amplitude sin(2 pi t / T + phase).
Waveform sinusoid(const WaveParameters& p);
/// The periodic ramp of §3.2.2 / Fig. 3.10: a triangle wave that rises from offset - amplitude
/// to offset + amplitude during rise_fraction of the period and falls back during the rest;
/// rise_fraction in (0, 1]: 0.5 a symmetric triangle (in phase with the sinusoid), 1 the classic
/// sawtooth (rises over the whole period, then drops). Starts at the offset going up: the drop
/// of the classic sawtooth is at s = 1/2.
Waveform sawtooth(const WaveParameters& p, double rise_fraction = 0.5);
/// Square wave, duty 0.5: offset + amplitude for s in [0, 1/2), offset - amplitude for
/// s in [1/2, 1).
Waveform block(const WaveParameters& p);
/// A constant.
Waveform hold(double value);
/// `from` until start_s, then linear to `to` over duration_s > 0, then `to`.
Waveform ramp(double from, double to, double start_s, double duration_s);

/// One segment of a smooth profile: hold the current value for hold_s >= 0, then move to
/// `target` over move_s > 0.
struct ProfileMove {
  double hold_s = 0;
  double target = 0;
  double move_s = 1;
};
/// Piecewise profile: starts at start_value, then per move a hold and a quintic blend
/// v + (target - v) (10 u^3 - 15 u^4 + 6 u^5), u = (t - t_start) / move_s, whose first and
/// second derivatives vanish at both ends (C2); holds the last target afterwards.
Waveform smooth_profile(double start_value, const std::vector<ProfileMove>& moves);

/// Composed shapes. The sum of waves: y = sum of the terms (each with its own offset, usually 0,
/// plus `offset`), e.g. 5.5 + sin(2 pi t / 12) + 0.5 sin(2 pi t / 5).
Waveform sum_of(const std::vector<Waveform>& terms, double offset = 0.0);
/// A piecewise sequence: piece i for duration_s[i] > 0, each on its own clock (time from the
/// piece's start), the last one held at its end value afterwards. Jumps between pieces are kept
/// (a step), as a block's: the derivative there is the next piece's.
struct Piece {
  Waveform wave;
  double duration_s = 0;
};
Waveform sequence_of(const std::vector<Piece>& pieces);
double total_duration_s(const std::vector<Piece>& pieces);

/// A wave written as KIND:key=value,...: sinusoid, sawtooth, block (amplitude, offset, period,
/// phase, and rise for the sawtooth), hold (value), ramp (from, to); `duration` (s) is the piece
/// length in a sequence. Unset keys: amplitude 1, offset 0, period 10, phase 0, rise 0.5; a hold's
/// value and a ramp's ends must be given. Throws TrajectoryError naming the spec and the key.
struct WaveSpec {
  Waveform wave;
  double duration_s = 0;  ///< 0: not given
  double period_s = 0;    ///< 0: not periodic
};
WaveSpec parse_wave_spec(const std::string& spec);

/// The uniform grid t_k = k / rate_Hz, k = 0 .. floor(duration_s rate_Hz) (the end is included
/// when it falls on the grid, to 1e-9 of a sample). Throws TrajectoryError naming duration_s or
/// rate_Hz if either is not positive and finite, or if the grid would exceed 10^7 rows.
std::vector<double> uniform_times(double duration_s, double rate_Hz);
/// A waveform at the given times.
std::vector<double> sample_values(const Waveform& w, const std::vector<double>& time_s);
/// The exact derivative at the given times (column unit per s).
std::vector<double> sample_derivative(const Waveform& w, const std::vector<double>& time_s);
/// A one-column trajectory of the waveform on uniform_times(duration_s, rate_Hz).
Trajectory sample(const Waveform& w, double duration_s, double rate_Hz,
                  const std::string& column = "q_mm");

// --------------------------------------------------------------------------- finger (ch. 4)

/// Which of the two joint solutions of 4.2 for one tip point.
enum class ElbowBranch { positive, negative };  ///< phi2 >= 0 (the thesis's) or phi2 <= 0

/// Joint angles (rad) for a tip point (m) on the chosen branch. Returns false when the point is
/// out of reach (its distance from joint 1 outside [|L1 - L2|, L1 + L2]).
bool finger_joint_angles(const models::FingerGeometry& g, double x_m, double y_m,
                         ElbowBranch branch, double& phi1_rad, double& phi2_rad);
/// Joint rates for a tip velocity, phi_dot = J^-1 r_dot (4.3), rad/s. Throws TrajectoryError
/// at a singular configuration (|det J| < 1e-12 m^2, the links aligned).
std::array<double, 2> finger_joint_rates(const models::FingerGeometry& g, double phi1_rad,
                                         double phi2_rad, double x_dot_m_per_s,
                                         double y_dot_m_per_s);

/// The tip circle of 4.12: x = cx + r cos(2 pi t / T + phase), y = cy + r sin(...).
struct TipCircle {
  double centre_x_m = 0.135;  ///< 135 mm (4.12)
  double centre_y_m = 0.145;  ///< 145 mm (4.12)
  double radius_m = 0.010;    ///< 10 mm (4.12), >= 0
  double period_s = 20.0;     ///< T: 20, 60, 100 s in Fig. 4.12
  double phase_rad = 0.0;
};
/// The circle on uniform_times(duration_s, rate_Hz) with its joint angles by the inverse of 4.2
/// (phi1 unwrapped to be continuous). Columns phi1_rad, phi2_rad, x_mm, y_mm. A point out of
/// reach throws TrajectoryError naming the time and the point.
Trajectory finger_circle(const TipCircle& c, double duration_s, double rate_Hz,
                         const models::FingerGeometry& g = {},
                         ElbowBranch branch = ElbowBranch::positive);

/// The loaded finger of §4.7.3: joints held at hold_phi_rad (45 deg, 45 deg in the thesis), tip
/// r_d from 4.2, and the known tip force of the spring, F = [0, k_s (r_s(t) + l_s,ref - r_yd)]
/// with r_s(t) = r_s0 + a sin(2 pi t / T) (4.14-4.15). Columns phi1_rad, phi2_rad, x_mm, y_mm,
/// tip_force_x_N, tip_force_y_N.
Trajectory finger_tip_load(const models::TipSpringLoad& load, double duration_s, double rate_Hz,
                           const models::FingerGeometry& g = {},
                           std::array<double, 2> hold_phi_rad = {0.7853981633974483,
                                                                 0.7853981633974483});
/// The exact dF_y/dt of 4.14-4.15, N/s.
double tip_force_y_rate_N_per_s(const models::TipSpringLoad& load, double t_s);

// --------------------------------------------------------------------------- frame (§5.5)

/// The desired-curvature sets of Table 5.10, named as a plate with a hole would bend.
enum class FrameShape { sphere, cylinder, saddle };
const char* to_string(FrameShape s);
/// Table 5.10: curvature of beam i = sign[i] * Psi_d(t): sphere {1, 1, 1, 1}, cylinder
/// {1, 0, 1, 0}, saddle {1, -1, 1, -1}.
std::array<double, 4> frame_shape_signs(FrameShape s);
/// Columns curvature1_per_m .. curvature4_per_m = sign[i] * psi_d(t) on uniform_times
/// (psi_d in 1/m; §5.6: a sinusoid or sawtooth of amplitude 0.2 1/m, period 5 or 10 s).
Trajectory frame_trajectory(FrameShape s, const Waveform& psi_d_per_m, double duration_s,
                            double rate_Hz);

// --------------------------------------------------------------------------- derivatives

/// dy/dt by second-order finite differences on a possibly non-uniform grid: three-point central
/// differences inside, three-point one-sided differences at the ends (two-point with only two
/// samples). Error O(h^2) for smooth y. Throws TrajectoryError if the sizes differ, there are
/// fewer than two samples or time does not increase.
std::vector<double> central_differences(const std::vector<double>& time_s,
                                        const std::vector<double>& y);
/// d2y/dt2 by the three-point second difference on a possibly non-uniform grid (exact for
/// quadratics; O(h) where the grid is not uniform, O(h^2) where it is); each end takes its
/// neighbour's value. Throws TrajectoryError like central_differences, or with fewer than three
/// samples.
std::vector<double> second_differences(const std::vector<double>& time_s,
                                       const std::vector<double>& y);
/// central_differences of every column: result[c][row], in the column's unit per s.
std::vector<std::vector<double>> time_derivatives(const Trajectory& t);

}  // namespace smactl::trajectories
