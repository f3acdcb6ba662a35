#pragma once
// Internal, Ipopt engine only: the cheap clock behind Ipopt's task timers (ipopt_backend.cpp).

namespace helisynth::detail {

/// How many getrusage(RUSAGE_SELF) calls Ipopt has made inside NewtonEngine::minimise in
/// this process, each answered from CLOCK_MONOTONIC instead of a system call: a test checks
/// that the interposition is in effect.
long long ipopt_clock_reads();

/// Tests only: false sends Ipopt's getrusage calls to the system call again (the default,
/// true, is the cheap clock), so that a test can show the iterates do not depend on it.
void set_ipopt_cheap_clock(bool enabled);

}  // namespace helisynth::detail
