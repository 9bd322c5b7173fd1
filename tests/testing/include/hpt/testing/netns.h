#pragma once
/// @file
/// Helpers of the tests that make network namespaces (two "PCs" joined by veth pairs, addresses
/// from 10.77.0.0/24 only; docs/architecture.md section 9).

#include <sys/types.h>

#include <initializer_list>
#include <string>

namespace hpt::testing {

/// The first of `candidates` (absolute paths) that is an executable file; empty when none is.
std::string FindExecutable(std::initializer_list<const char*> candidates);

/// iproute2's `ip` in /usr/sbin, /sbin, /usr/bin or /bin; empty when it is in none.
std::string FindIp();

/// Why this machine cannot make network namespaces (empty: it can): not root (`needs` says what
/// the test makes, e.g. "network namespaces, a veth pair"), no `ip`, or `ip netns list` fails.
std::string CannotMakeNamespaces(const std::string& needs);

/// Expects that none of the namespaces `hpt_demo --two-pc` with process id `demo` makes
/// (hpt-demo-<pid>-client, -server, -wire) is left: none in /run/netns, none listed by `ip netns`.
void ExpectDemoNamespacesDeleted(pid_t demo);

}  // namespace hpt::testing
