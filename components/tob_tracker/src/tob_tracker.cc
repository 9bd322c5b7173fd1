#include "hpt/tob_tracker/tob_tracker.h"

#include <algorithm>
#include <cmath>

#include "hpt/models/disc_imaging.h"

namespace hpt::tob_tracker {

std::span<const EnumName<FlangeMode>> EnumNames(FlangeMode) {
  static constexpr EnumName<FlangeMode> kNames[] = {{FlangeMode::kInterpolate, "interpolate"},
                                                    {FlangeMode::kLatest, "latest"}};
  return kNames;
}

bool FlangePoseHistory::Add(TimeNs stamp_ns, const Pose& X_W_F) {
  if (!samples_.empty() && stamp_ns <= samples_.back().stamp_ns) return false;
  samples_.push_back(Sample{stamp_ns, X_W_F});
  while (samples_.size() > capacity_) samples_.pop_front();
  return true;
}

std::optional<Pose> FlangePoseHistory::At(TimeNs t, TimeNs max_extrapolation_ns) const {
  if (samples_.empty()) return std::nullopt;
  const std::size_t n = samples_.size();
  const auto extrapolate = [&](const Sample& a, const Sample& b, const Sample& end) -> Pose {
    // A velocity from two samples further apart than kMaxVelocityBaseNs is not trusted: hold.
    if (&a == &b || b.stamp_ns - a.stamp_ns > kMaxVelocityBaseNs) return end.X_W_F;
    const double s = static_cast<double>(t - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
    return ConstantVelocityPose(a.X_W_F, b.X_W_F, s);
  };
  if (t <= samples_.front().stamp_ns) {
    if (samples_.front().stamp_ns - t > max_extrapolation_ns) return std::nullopt;
    return extrapolate(samples_[0], samples_[n > 1 ? 1 : 0], samples_.front());
  }
  if (t >= samples_.back().stamp_ns) {
    if (t - samples_.back().stamp_ns > max_extrapolation_ns) return std::nullopt;
    return extrapolate(samples_[n > 1 ? n - 2 : n - 1], samples_[n - 1], samples_.back());
  }
  // First sample after t (binary search; the deque is sorted by stamp).
  std::size_t lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (samples_[mid].stamp_ns <= t) lo = mid; else hi = mid;
  }
  const Sample& a = samples_[lo];
  const Sample& b = samples_[hi];
  const double s = static_cast<double>(t - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  return InterpolatePose(a.X_W_F, b.X_W_F, s);
}

Eigen::Matrix<double, 6, 6> PoseCovarianceInW(const TobEstimate& e, const Pose& X_F_C) {
  Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
  if (!e.world_valid) return c;
  const Eigen::Matrix3d R = (e.X_W_F * X_F_C).linear();
  c.topLeftCorner<3, 3>() = R * e.position_cov_C_mm2 * R.transpose();
  c.bottomRightCorner<3, 3>() = R * e.angle_cov_C_rad2 * R.transpose();
  return c;
}

std::optional<TimeNs> FlangePoseHistory::NewestStamp() const {
  if (samples_.empty()) return std::nullopt;
  return samples_.back().stamp_ns;
}

std::optional<Pose> FlangePoseHistory::Latest() const {
  if (samples_.empty()) return std::nullopt;
  return samples_.back().X_W_F;
}

Status TobTrackerConfig::Validate() const {
  ConfigProblems p;
  p.Merge("camera", camera.Validate());
  p.Merge("tob", tob.Validate());
  p.Check(x_f_c_mm.allFinite(), "x_f_c_mm", "must be finite");
  p.Check(x_f_c_ypr_deg.allFinite(), "x_f_c_ypr_deg", "must be finite");
  p.Check(max_flange_extrapolation_ms >= 0.0, "max_flange_extrapolation_ms",
          ValueToString(max_flange_extrapolation_ms) + " must be >= 0");
  p.Check(max_side_error_mm > 0.0, "max_side_error_mm", ValueToString(max_side_error_mm) + " must be > 0");
  p.Check(bias_iterations >= 0 && bias_iterations <= 10, "bias_iterations",
          ValueToString(bias_iterations) + " is outside [0, 10]");
  p.Check(centroid_sigma_px > 0.0, "centroid_sigma_px", ValueToString(centroid_sigma_px) + " must be > 0");
  return p.ToStatus("TOB tracker config");
}

Expected<TobTracker> TobTracker::Create(const TobTrackerConfig& config) {
  HPT_TRY(config.Validate());
  HPT_ASSIGN_OR_RETURN(models::PsvsCamera cam, models::PsvsCamera::Create(config.camera));
  HPT_ASSIGN_OR_RETURN(models::TobModel tob, models::TobModel::Create(config.tob));
  return TobTracker(config, cam, tob);
}

TobTracker::TobTracker(const TobTrackerConfig& config, models::PsvsCamera camera, models::TobModel tob)
    : config_(config), camera_(camera), tob_(tob) {
  X_F_C_ = MakePose(RotationFromEulerZYX(DegToRad(config.x_f_c_ypr_deg.x()), DegToRad(config.x_f_c_ypr_deg.y()),
                                         DegToRad(config.x_f_c_ypr_deg.z())),
                    config.x_f_c_mm);
}

namespace {
using Vector9d = Eigen::Matrix<double, 9, 1>;

// (g, rotation error vector against R0, tip) of eqs. (7)-(9) for nine point coordinates.
std::optional<Vector9d> FrameFunction(const Vector9d& p, const Eigen::Matrix3d& R0, const Eigen::Vector3d& tip_G) {
  const auto X = models::TobFrameFromSources(p.segment<3>(0), p.segment<3>(3), p.segment<3>(6));
  if (!X) return std::nullopt;
  Vector9d f;
  f.segment<3>(0) = X->translation();
  f.segment<3>(3) = RotationLog(X->linear() * R0.transpose());
  f.segment<3>(6) = *X * tip_G;
  return f;
}
}  // namespace

TobEstimate TobTracker::EstimateFromIdentified(const std::array<PointObservation, 3>& abc) const {
  TobEstimate e;
  const auto X = models::TobFrameFromSources(abc[0].p_C_mm, abc[1].p_C_mm, abc[2].p_C_mm);
  if (!X) {
    e.note = "the three points are collinear";
    return e;
  }
  e.status = TobStatus::kFull;
  e.sources_seen = 3;
  e.source_mask = 0b111;
  e.X_C_G = *X;
  e.X_C_P = *X * tob_.X_G_P();
  // Covariance through a central-difference Jacobian of eqs. (7)-(9).
  Vector9d p;
  Eigen::Matrix<double, 9, 9> S = Eigen::Matrix<double, 9, 9>::Zero();
  for (int k = 0; k < 3; ++k) {
    p.segment<3>(3 * k) = abc[static_cast<std::size_t>(k)].p_C_mm;
    S.block<3, 3>(3 * k, 3 * k) = abc[static_cast<std::size_t>(k)].cov_mm2;
  }
  const Eigen::Vector3d tip = config_.tob.tip_mm;
  Eigen::Matrix<double, 9, 9> J;
  constexpr double h = 1e-4;  // mm
  for (int i = 0; i < 9; ++i) {
    Vector9d pp = p, pm = p;
    pp(i) += h;
    pm(i) -= h;
    const auto fp = FrameFunction(pp, X->linear(), tip);
    const auto fm = FrameFunction(pm, X->linear(), tip);
    if (!fp || !fm) {
      J.col(i).setZero();
      continue;
    }
    J.col(i) = (*fp - *fm) / (2.0 * h);
  }
  const Eigen::Matrix<double, 9, 9> C = J * S * J.transpose();
  e.position_cov_C_mm2 = C.block<3, 3>(0, 0);
  e.angle_cov_C_rad2 = C.block<3, 3>(3, 3);
  e.tip_cov_C_mm2 = C.block<3, 3>(6, 6);
  return e;
}

void TobTracker::Finish(TimeNs stamp_ns, TobEstimate* e) const {
  e->stamp_ns = stamp_ns;
  e->position_sigma_mm = e->position_cov_C_mm2.diagonal().cwiseMax(0.0).cwiseSqrt();
  e->c_g = ToStateVector(e->X_C_G);
  e->c_p = ToStateVector(e->X_C_P);
  std::optional<Pose> X_W_F;
  if (config_.flange_mode == FlangeMode::kLatest) {
    X_W_F = history_.Latest();
  } else {
    X_W_F = history_.At(stamp_ns, SecondsToNs(config_.max_flange_extrapolation_ms / 1000.0));
  }
  if (!X_W_F) {
    // No world pose: the wire status is kTobNoWorldPose (TobStatusCode), w_* stay identity.
    if (!e->note.empty()) e->note += "; ";
    e->note += history_.size() == 0 ? "no flange pose received yet"
                                    : "no flange pose within " + ValueToString(config_.max_flange_extrapolation_ms) +
                                          " ms of the capture time";
    return;
  }
  e->world_valid = true;
  e->X_W_F = *X_W_F;
  e->X_W_G = *X_W_F * X_F_C_ * e->X_C_G;  // step 8 of the paper
  e->X_W_P = e->X_W_G * tob_.X_G_P();      // eq. (9)
  if (e->status == TobStatus::kPositionOnly) e->X_W_P = e->X_W_G;
  e->w_f = ToStateVector(e->X_W_F);
  e->w_g = ToStateVector(e->X_W_G);
  e->w_p = ToStateVector(e->X_W_P);
}

TobEstimate TobTracker::Process(TimeNs stamp_ns, std::span<const PointObservation> points) const {
  TobEstimate e;
  const std::size_t k = points.size();
  if (k == 0 || k > 3) {
    e.note = k == 0 ? "no source seen" : std::to_string(k) + " points: more than the three TOB sources";
    e.stamp_ns = stamp_ns;
    return e;
  }
  const auto position_only = [&](const std::string& why) {
    TobEstimate p;
    p.status = TobStatus::kPositionOnly;
    p.sources_seen = static_cast<int>(k);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& q : points) {
      mean += q.p_C_mm;
      cov += q.cov_mm2;
    }
    const double kd = static_cast<double>(k);
    p.X_C_G = MakeTranslation(mean.x() / kd, mean.y() / kd, mean.z() / kd);
    p.X_C_P = p.X_C_G;
    p.position_cov_C_mm2 = cov / (kd * kd);
    p.tip_cov_C_mm2 = p.position_cov_C_mm2;
    p.note = why;
    Finish(stamp_ns, &p);
    return p;
  };
  if (k < 3) return position_only(std::to_string(k) + " of 3 sources seen: position of their mean only");

  const auto id = tob_.Identify({points[0].p_C_mm, points[1].p_C_mm, points[2].p_C_mm});
  if (!id) return position_only("no labelling of the three points faces the camera");
  if (id->rms_side_error_mm > config_.max_side_error_mm) {
    TobEstimate p = position_only("triangle misses the TOB model by " + ValueToString(id->rms_side_error_mm) +
                                  " mm RMS: position of the mean only");
    p.side_rms_mm = id->rms_side_error_mm;
    return p;
  }
  std::array<PointObservation, 3> abc;
  for (int s = 0; s < 3; ++s) abc[static_cast<std::size_t>(s)] = points[static_cast<std::size_t>(id->index[static_cast<std::size_t>(s)])];
  TobEstimate est = EstimateFromIdentified(abc);
  if (est.status != TobStatus::kFull) return position_only(est.note);

  // Tilted-disc bias correction (see the header): the measured centroid is the imaged-area
  // centroid; subtract its predicted offset from the image of the disc centre and re-solve.
  if (config_.bias_iterations > 0) {
    std::array<models::StereoPixels, 3> measured;
    for (int s = 0; s < 3; ++s) {
      const auto& r = abc[static_cast<std::size_t>(s)].rectified;
      measured[static_cast<std::size_t>(s)] =
          config_.camera.undistortion ? models::StereoPixels{camera_.Distort(r.right_px), camera_.Distort(r.left_px)} : r;
    }
    for (int it = 0; it < config_.bias_iterations; ++it) {
      std::array<PointObservation, 3> corrected = abc;
      bool ok = true;
      const Eigen::Matrix3d R = est.X_C_G.linear();
      for (int s = 0; s < 3 && ok; ++s) {
        const Eigen::Vector3d centre = est.X_C_G * tob_.sources_G()[static_cast<std::size_t>(s)];
        models::StereoPixels px = measured[static_cast<std::size_t>(s)];
        for (int view = 0; view < 2; ++view) {
          const models::ImagedDisc d = models::ImageDisc(camera_, view, centre, R, tob_.disc_radius_mm(), 64);
          if (!d.visible) {
            ok = false;
            break;
          }
          (view == 0 ? px.right_px : px.left_px) -= d.area_centroid_px - d.centre_px;
        }
        if (!ok) break;
        const auto r = camera_.Rectify(px.right_px);
        const auto l = camera_.Rectify(px.left_px);
        if (!r || !l) {
          ok = false;
          break;
        }
        // The corrected point's covariance from this tracker's centroid noise.
        Eigen::Matrix3d cov;
        const double sigma = config_.centroid_sigma_px * std::max(1.0, abc[static_cast<std::size_t>(s)].sigma_scale);
        const auto p = camera_.Triangulate(models::StereoPixels{*r, *l}, sigma, &cov);
        if (!p) {
          ok = false;
          break;
        }
        corrected[static_cast<std::size_t>(s)].p_C_mm = *p;
        corrected[static_cast<std::size_t>(s)].cov_mm2 = cov;
        corrected[static_cast<std::size_t>(s)].rectified = models::StereoPixels{*r, *l};
      }
      if (!ok) break;
      TobEstimate next = EstimateFromIdentified(corrected);
      if (next.status != TobStatus::kFull) break;
      est = next;
    }
  }
  est.side_rms_mm = id->rms_side_error_mm;
  Finish(stamp_ns, &est);
  return est;
}

}  // namespace hpt::tob_tracker
