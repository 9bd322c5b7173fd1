#include "hpt/calib/synthetic_pivot.h"

#include <cmath>

#include <Eigen/Geometry>

namespace hpt::calib {

PivotSimData SimulatePivot(const PivotSimOptions& o, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, o.source_noise_mm);
  PivotSimData d;
  const double cos_max = std::cos(DegToRad(o.cone_half_angle_deg));
  for (int i = 0; i < o.num_stations; ++i) {
    // Uniform direction on the spherical cap, then a free spin about it.
    const double cz = 1.0 - u01(*rng) * (1.0 - cos_max);
    const double phi = 2.0 * kPi * u01(*rng);
    const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz));
    const Eigen::Vector3d w(sz * std::cos(phi), sz * std::sin(phi), cz);
    const Eigen::Matrix3d align = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), w).toRotationMatrix();
    const Eigen::Matrix3d R = align * RotationExp(Eigen::Vector3d(0, 0, 2.0 * kPi * u01(*rng)));
    Eigen::Vector3d pivot = o.pivot_W_mm;
    const bool slipped = u01(*rng) < o.slipped_fraction;
    if (slipped) {
      const Eigen::Vector3d dir = Eigen::Vector3d(u01(*rng) - 0.5, u01(*rng) - 0.5, u01(*rng) - 0.5).normalized();
      pivot += (o.min_slip_mm + (o.max_slip_mm - o.min_slip_mm) * u01(*rng)) * dir;
    }
    const Eigen::Vector3d t = pivot - R * o.tip_G_mm;
    PivotStation s;
    for (const auto& a : o.sources_G) s.sources_W.push_back(R * a + t + Eigen::Vector3d(noise(*rng), noise(*rng), noise(*rng)));
    s.X_W_G = *FitRigid(o.sources_G, s.sources_W);
    d.stations.push_back(std::move(s));
    d.slipped.push_back(slipped);
  }
  return d;
}

}  // namespace hpt::calib
