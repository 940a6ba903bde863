#pragma once
// Hands SparseLdl to Ipopt as its "ma27" linear solver (through Ipopt's public LSL_setMA27
// hook), so `linear_solver ma27` uses it. The entry points keep all state in Ipopt's
// MA27 work arrays, as MA27 does, so any number of Ipopt instances may use them.

namespace narrate::kkt {

/// Registers the solver with Ipopt's loader; idempotent and thread-safe.
void install_ipopt_ma27();

}  // namespace narrate::kkt
