// The schemas of the core's settings that several configurations share (config/schema.h): a
// compensation band (drive_node, markers_node, the scenario files) and a floor patch of other
// friction (physics_node, the scenario files), so that each is parsed and checked by one piece
// of code wherever it is written.
#pragma once

#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/config/schema.h"
#include "offset_diff_drive/physics_settings.h"

namespace odd {

/// One band of a compensation region as written: speed_min, speed_max [m/s], offset_min_deg,
/// offset_max_deg [deg] from pure pull (required; kept in radians).
const config::Schema<CompensationBand>& compensationBandSchema();

/// A floor patch as written: x_min, x_max, y_min, y_max [m] and mu_rolling (required),
/// mu_lateral (default: mu_rolling).
const config::Schema<FrictionPatch>& frictionPatchSchema();

/// The region of the bands; config::Error naming `where` if they break CompensationRegion's rules
/// (none, or overlapping nothing: the item schema has checked each band).
CompensationRegion compensationRegion(const std::vector<CompensationBand>& bands,
                                      const std::string& where);

/// drive_node's default region: +-25 deg around pure pull at every speed (README: a person
/// driving with cmd_vel expects the platform to go where they point it).
std::vector<CompensationBand> defaultCompensationBands();

}  // namespace odd
