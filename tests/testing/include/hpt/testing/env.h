#pragma once
/// @file
/// Where tests find their data and put their output.

#include <filesystem>
#include <string>

namespace hpt::testing {

/// The source tree: HPT_SOURCE_DIR when set (to run a moved build tree), else the compile-time path.
std::filesystem::path SourceDir();

/// The build tree: HPT_BINARY_DIR when set, else the compile-time path.
std::filesystem::path BinaryDir();

/// `tests/data` of the source tree: the fixtures, among them the independently computed vision
/// fixtures (`psvs_frames/`, `psvs_projection_vectors.csv`; see `tests/data/README.md`).
std::filesystem::path FixtureDir();

/// Whether the full-size Monte Carlo runs are asked for: HPT_FULL_MONTE_CARLO=1 in the environment.
/// The suite's seeded Monte Carlo tests then draw as many trials and seeds as the figures of
/// docs/validation.md; by default they draw a smaller seeded subset with the same bounds, so that
/// the whole suite stays within minutes (`HPT_FULL_MONTE_CARLO=1 ctest -R <test>` reproduces the
/// published figures).
bool FullMonteCarlo();

/// `quick` by default, `full` when FullMonteCarlo(): a trial or seed count of a Monte Carlo test.
int MonteCarloCount(int quick, int full);

/// A fresh, empty folder for this test (under the build tree), named after the running test.
std::filesystem::path MakeTempDir();

/// A DDS domain id for this test process (from its pid, 10..209), so that tests running at the
/// same time never see each other's participants.
int UniqueDomainId();

/// A suffix for topic names unique to this process ("_p12345").
std::string UniqueTopicSuffix();

}  // namespace hpt::testing
