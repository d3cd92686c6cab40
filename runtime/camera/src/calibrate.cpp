#include <smactl/runtime/camera/calibrate.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <set>

namespace smactl::runtime::camera {

const std::array<const char*, CalibrationResult::kParameters>& CalibrationResult::names() {
  static const std::array<const char*, kParameters> n = {"distance_S_m", "lens_to_ccd_B_m",
                                                         "frame_angle_rad", "frame_offset_m",
                                                         "frame_height_m"};
  return n;
}

namespace {

using Params = Eigen::Matrix<double, CalibrationResult::kParameters, 1>;

CameraGeometry with(const CameraGeometry& g0, const Params& p) {
  CameraGeometry g = g0;
  g.distance_S_m = p[0];
  g.lens_to_ccd_B_m = p[1];
  g.frame_angle_rad = p[2];
  g.frame_offset_m = p[3];
  g.frame_height_m = p[4];
  return g;
}

Eigen::VectorXd residuals(const CameraGeometry& g0, const Params& p,
                          std::span<const CalibrationObservation> obs) {
  const CameraGeometry g = with(g0, p);
  Eigen::VectorXd r(4 * static_cast<Eigen::Index>(obs.size()));
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const CalibrationObservation& o = obs[i];
    const MarkerImages pr = project(g, frame_point(g, o.a_m, o.b_m, o.w_m));  // 5.36
    const auto k = static_cast<Eigen::Index>(4 * i);
    r[k] = pr.x_px - o.images.x_px;
    r[k + 1] = pr.y_px - o.images.y_px;
    r[k + 2] = pr.xm_px - o.images.xm_px;
    r[k + 3] = pr.ym_px - o.images.ym_px;
  }
  return r;
}

}  // namespace

CalibrationResult calibrate(const CameraGeometry& start,
                            std::span<const CalibrationObservation> obs) {
  std::set<int> markers;
  for (const CalibrationObservation& o : obs) {
    if (o.marker < 0 || o.marker >= kMarkers) {
      throw CameraError("calibrate: marker " + std::to_string(o.marker + 1) + " is not one of 1..8");
    }
    markers.insert(o.marker);
  }
  if (obs.size() < 6 || markers.size() < 3) {
    throw CameraError("calibrate: " + std::to_string(obs.size()) + " observations of " +
                      std::to_string(markers.size()) +
                      " markers: need at least 6 observations of at least 3 markers");
  }
  start.validate();
  Params p;
  p << start.distance_S_m, start.lens_to_ccd_B_m, start.frame_angle_rad, start.frame_offset_m,
      start.frame_height_m;
  const Params step = (Params() << 1e-4, 1e-7, 1e-6, 1e-6, 1e-6).finished();
  const auto jacobian = [&](const Params& q) {
    Eigen::MatrixXd J(4 * static_cast<Eigen::Index>(obs.size()), CalibrationResult::kParameters);
    for (int j = 0; j < CalibrationResult::kParameters; ++j) {
      Params a = q, b = q;
      a[j] += step[j];
      b[j] -= step[j];
      J.col(j) = (residuals(start, a, obs) - residuals(start, b, obs)) / (2 * step[j]);
    }
    return J;
  };
  CalibrationResult res;
  Eigen::VectorXd r = residuals(start, p, obs);
  double cost = r.squaredNorm(), lambda = 1e-3;
  int it = 0;
  for (; it < 200; ++it) {
    const Eigen::MatrixXd J = jacobian(p);
    const Eigen::Matrix<double, 5, 5> JtJ = J.transpose() * J;
    const Params g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 20 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = JtJ;
      A.diagonal() *= 1.0 + lambda;
      const Params d = A.ldlt().solve(-g);
      const Params q = p + d;
      if (!(q[0] > 10 * q[1] && q[1] > 0 && q[2] > 0.05 && q[2] < M_PI / 2 - 0.05)) {
        lambda *= 10;
        continue;
      }
      const Eigen::VectorXd rq = residuals(start, q, obs);
      if (rq.squaredNorm() < cost) {
        const bool small = (d.array().abs() < 1e-10 * (1 + p.array().abs())).all();
        p = q;
        r = rq;
        const double old = cost;
        cost = rq.squaredNorm();
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        if (small || old - cost < 1e-14 * (1 + old)) res.converged = true;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) {
      res.converged = true;  // no step lowers the cost: a minimum to the steps' precision
      break;
    }
    if (res.converged) break;
  }
  const Eigen::MatrixXd J = jacobian(p);
  const Eigen::Matrix<double, 5, 5> JtJ = J.transpose() * J;
  // conditioning of the scaled normal equations (units differ: scale by the diagonal)
  const Eigen::Matrix<double, 5, 1> dsc = JtJ.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, 5, 5> scaled = dsc.asDiagonal() * JtJ * dsc.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> eig(scaled, Eigen::EigenvaluesOnly);
  const double rcond = eig.eigenvalues().minCoeff() / eig.eigenvalues().maxCoeff();
  if (!(rcond > 1e-14)) {
    throw CameraError("calibrate: the observations do not determine S, B, the frame angle and "
                      "placement (normal equations singular, rcond " + std::to_string(rcond) +
                      "): give markers at several out-of-plane positions w_mm");
  }
  const double n = static_cast<double>(r.size());
  res.observations = static_cast<int>(obs.size());
  res.iterations = it + 1;
  res.rms_px = std::sqrt(r.squaredNorm() / n);
  const double s2 = r.squaredNorm() / std::max(1.0, n - CalibrationResult::kParameters);
  const Eigen::Matrix<double, 5, 5> cov = JtJ.inverse() * s2;
  for (int j = 0; j < CalibrationResult::kParameters; ++j) {
    res.value[j] = p[j];
    res.sigma[j] = std::sqrt(std::max(0.0, cov(j, j)));
  }
  res.geometry = with(start, p);
  return res;
}

}  // namespace smactl::runtime::camera
