// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A removal (docs/tractor.md §3.3): its first phase is the detumble engine's run (simulate():
// any guidance -- the held one detumbles any tumble --, potential law, truth and control
// model, charging, sensing), exiting at Scenario::stop_T_ratio; the transfer and tug phases
// then run on the tractor engine (tractor.hpp) from the state the detumble left, with one
// phase list, one clock and one result. The two engines are still two loops (the one loop over
// phases is docs/engine.md §3's plan); what crosses the boundary is the physical state:
// the target's orbit, attitude and rate, the servicer's position, velocity, mass and Delta-V.
#include <vector>

#include "touchless/simulator.hpp"
#include "touchless/tractor.hpp"

namespace touchless {

struct RemovalResult {
  Result detumble;            //!< the detumble phase: every array of the detumble engine (partial if it failed)
  tractor::TugResult mission; //!< the mission: phases[0] is the detumble's summary, the samples are the tug engine's
};

//! Throws InvalidInput naming "phases[0].scenario.<field>" (or the tug setting) when the
//! detumble scenario and the tug settings do not describe the same craft and orbit: the tug's
//! box-and-panel target with the scenario's mass properties, the servicer's radius and mass,
//! k_c, a circular relative orbit (not fixed-inertial) and an equatorial circular tug orbit.
void validate_removal(const Scenario& detumble, const tractor::TugSettings& base);

//! The tractor engine's state at the last sample of the detumble run r (docs/tractor.md §3.3):
//! the target on the scenario's circular orbit of mean motion n (radius (mu/n^2)^(1/3), N = H
//! at t = 0), the servicer at r_H, the servicer's mass from the rocket equation with base.isp_s.
tractor::Handover handover_state(const Result& r, const tractor::TugSettings& base);

//! Runs a removal: the detumble scenario (its hours the phase's longest time, its stop_T_ratio
//! the phase's exit), then `phases` (transfer and tug) from where it left. Bad input throws
//! InvalidInput before anything runs; a failed detumble returns its partial result with the
//! mission status "failed" and the later phases "not-started".
RemovalResult run_removal(const Scenario& detumble, const tractor::TugSettings& base,
                          const std::vector<tractor::TugPhase>& phases);

}  // namespace touchless
