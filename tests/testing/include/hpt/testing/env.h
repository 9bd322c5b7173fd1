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

/// A DDS domain id of this test process's own, the same at every call: leased (framework/
/// domain_lease.h) from 10..209 for the process's life, so that no other process that leases
/// (another test, a Node test, hpt_demo choosing its domain) uses it meanwhile. The first try is
/// 10 + pid % 200. Without the lease registry (/dev/shm not writable) it is that id unleased, with
/// a line on stderr.
int UniqueDomainId();

/// The tests that kill a DDS process on purpose (SIGKILL), each with a domain of its own.
enum class ReservedDomain {
  kRecorderKill = 0,  ///< record_process_test: hpt_record killed mid-session
  kLinkLossKill = 1,  ///< link_loss_system_test: the ALTER adapter killed
};

/// The domain of `which` (220 + its number: outside the leased ids, UniqueDomainId's 10..209,
/// hpt_demo's 100..199 and the console tests'), with this machine's shared-memory ports of that domain
/// deleted first (Fast DDS's /dev/shm/fastrtps_port<N> files, their _el lock files and their
/// sem.*_mutex semaphores, N in [7400 + 250 d, 7650 + 250 d)).
///
/// Why: a process killed while it writes to a shared-memory port can leave the port's segment
/// so that Fast DDS 2.9 keeps reusing it and no participant of that domain discovers another
/// again, on that machine, until the files go (seen: one domain dead for hours after a killed
/// session; `fastdds shm clean` does not remove such a segment, which is not a zombie to it).
/// Only the reserved test uses its domain, so deleting its ports before it starts harms no one;
/// a kill then can at worst spoil its own domain, which its next run wipes again.
int ReservedDomainId(ReservedDomain which);

/// A suffix for topic names unique to this process ("_p12345").
std::string UniqueTopicSuffix();

}  // namespace hpt::testing
