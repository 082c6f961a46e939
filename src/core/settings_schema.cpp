#include "offset_diff_drive/settings_schema.h"

#include <cmath>

namespace odd {

namespace {
using config::detail::formatNumber;
using config::detail::formatShort;
}

const config::Schema<CompensationBand>& compensationBandSchema() {
  static const config::Schema<CompensationBand> schema = [] {
    config::Schema<CompensationBand> s("compensation band");
    s.number("speed_min", &CompensationBand::speed_min).unit("m/s").range(0.0, 100.0)
        .doc("the band applies from this speed of the input ...");
    s.number("speed_max", &CompensationBand::speed_max).unit("m/s").range(0.0, 100.0).openLow()
        .defaultText("no limit").doc("... up to this one (excluded)");
    s.number("offset_min_deg", &CompensationBand::offset_min).unit("deg").range(-180.0, 180.0)
        .scale(kPi / 180.0).required()
        .doc("the input's direction from pure pull, relative to the chassis: from ...");
    s.number("offset_max_deg", &CompensationBand::offset_max).unit("deg").range(-180.0, 180.0)
        .scale(kPi / 180.0).required().doc("... to (the pull region is -90 to 90)");
    s.rule([](const CompensationBand& b) -> std::string {
      if (!(b.offset_min <= b.offset_max)) {
        return "'offset_min_deg' = " + formatShort(rad2deg(b.offset_min)) +
               " deg must not exceed 'offset_max_deg' = " + formatShort(rad2deg(b.offset_max)) +
               " deg";
      }
      if (!(b.speed_min < b.speed_max)) {
        return "'speed_min' = " + formatNumber(b.speed_min) + " m/s must be below 'speed_max' = " +
               formatNumber(b.speed_max) + " m/s";
      }
      return "";
    });
    return s;
  }();
  return schema;
}

const config::Schema<FrictionPatch>& frictionPatchSchema() {
  static const config::Schema<FrictionPatch> schema = [] {
    config::Schema<FrictionPatch> s("friction patch");
    for (const auto& [key, member] : {std::pair<const char*, double FrictionPatch::*>{
                                          "x_min", &FrictionPatch::x_min},
                                      {"x_max", &FrictionPatch::x_max},
                                      {"y_min", &FrictionPatch::y_min},
                                      {"y_max", &FrictionPatch::y_max}}) {
      s.number(key, member).unit("m").range(-1e4, 1e4).required()
          .doc("the patch's extent in world, axis-aligned");
    }
    s.number("mu_rolling", &FrictionPatch::mu_rolling).range(0.0, 10.0).required()
        .doc("Coulomb friction along the wheels' rolling direction");
    s.number("mu_lateral", &FrictionPatch::mu_lateral).range(0.0, 10.0)
        .defaultText("mu_rolling").doc("and across it");
    s.finish([](FrictionPatch& f, const YAML::Node& item) {
      if (!item["mu_lateral"]) f.mu_lateral = f.mu_rolling;
    });
    s.rule([](const FrictionPatch& f) -> std::string {
      if (!(f.x_min <= f.x_max)) {
        return "'x_min' = " + formatNumber(f.x_min) + " m must not exceed 'x_max' = " +
               formatNumber(f.x_max) + " m";
      }
      if (!(f.y_min <= f.y_max)) {
        return "'y_min' = " + formatNumber(f.y_min) + " m must not exceed 'y_max' = " +
               formatNumber(f.y_max) + " m";
      }
      return "";
    });
    return s;
  }();
  return schema;
}

CompensationRegion compensationRegion(const std::vector<CompensationBand>& bands,
                                      const std::string& where) {
  try {
    return CompensationRegion(bands);
  } catch (const config::Error& e) {
    throw config::Error(where + ": " + e.what());
  }
}

std::vector<CompensationBand> defaultCompensationBands() {
  CompensationBand b;
  b.offset_min = -deg2rad(25.0);
  b.offset_max = deg2rad(25.0);
  return {b};
}

}  // namespace odd
