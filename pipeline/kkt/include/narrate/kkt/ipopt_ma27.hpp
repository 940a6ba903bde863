#pragma once
// Hands the project's sparse LDL^T to Ipopt as its "ma27" linear solver (through Ipopt's public
// LSL_setMA27 hook), so `linear_solver ma27` uses it. The entry points keep all state in
// Ipopt's MA27 work arrays, as MA27 does, so any number of Ipopt instances may use them.

#include <cstdint>
#include <string>

namespace narrate::kkt {

/// Registers the solver with Ipopt's loader; idempotent and thread-safe.
void install_ipopt_ma27();

/// Errors Ipopt cannot recover from that the solver reported on the calling thread (foreign or
/// stale work arrays, non-finite matrix entries, factors beyond 32-bit indices, a failed
/// ordering), counted since the thread started: a caller compares the count before and after
/// an Ipopt solve.
std::uint64_t unrecoverable_errors();
/// The last of those errors on the calling thread, in words ("" when there was none).
std::string last_unrecoverable_error();

}  // namespace narrate::kkt
