// Files a run writes: trajectory.csv, summary.json and reference.csv (docs/scenarios.md).
#pragma once

#include <string>

#include "offset_diff_drive/simulation.h"

namespace odd {

/// The trajectory.csv header, exactly as documented; the dynamic models add their columns.
std::string trajectoryCsvHeader(Model model);

/// Writes DIR/trajectory.csv, DIR/summary.json and DIR/reference.csv (creating DIR). Throws
/// std::runtime_error naming the file when it cannot be written.
void writeRun(const std::string& dir, const Scenario& sc, const RobotParams& p,
              const SimulationResult& r);

/// The summary as JSON text (keys carry their unit: _s, _m, _deg), with the robot's geometry
/// for plots.
std::string summaryJson(const Scenario& sc, const RobotParams& p, const Summary& m);

}  // namespace odd
