// The ODE robot as the scenario runner's plant (oddrive simulate --model ode): the scenario's
// impacts as forces on the bodies, the contacts as the rows' dynamic columns.
#pragma once

#include "offset_diff_drive/simulation.h"

namespace odd::physics {

/// The factory simulate() takes for Model::kOde. The plant steps at the scenario's dynamics_dt
/// with its physics: settings; a fault of the ODE model (an exploding state) is thrown as a
/// SimulationError naming it.
PlantFactory odePlantFactory();

}  // namespace odd::physics
