// Files a run writes: trajectory.csv, summary.json and reference.csv (docs/scenarios.md), and
// a trajectory read back, the runner's or one in its columns from elsewhere (a closed loop's bag).
#pragma once

#include <string>
#include <vector>

#include "offset_diff_drive/simulation.h"

namespace odd {

/// The trajectory.csv header, exactly as documented; the dynamic models add their columns.
std::string trajectoryCsvHeader(Model model);

/// Writes DIR/trajectory.csv, DIR/summary.json and DIR/reference.csv (creating DIR). Throws
/// std::runtime_error naming the file when it cannot be written.
void writeRun(const std::string& dir, const Scenario& sc, const RobotParams& p,
              const SimulationResult& r);

/// The rows of a trajectory.csv: the runner's, or any CSV with its column names (in any order).
/// t, x, y, theta_p, theta_c and beta are required; a column left out is zero in every row
/// (the derived columns phi, d_theta_c and gamma_err follow from the others when absent), so the
/// figures resting on it are zero too. Throws config::Error naming the file, the row and the
/// column for a missing required or unknown column, a repeated one, a row of the wrong length or
/// a value that is not a number.
std::vector<Sample> readTrajectory(const std::string& path);

/// The summary as JSON text (keys carry their unit: _s, _m, _deg), with the robot's geometry
/// for plots.
std::string summaryJson(const Scenario& sc, const RobotParams& p, const Summary& m);

}  // namespace odd
