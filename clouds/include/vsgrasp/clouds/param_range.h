#pragma once
// A parameter's valid range, written once beside the parameter and checked by both
// its YAML loader (ConfigNode::number(key, range)) and its params' validate(); the
// YAML comment states it as "range [MIN, MAX]" (tests/configs/test_config_comments.cpp).
#include <string>

namespace vsgrasp {

// Closed: [min, max].
struct ParamRange {
  double min = 0, max = 0;
  constexpr bool contains(double v) const { return v >= min && v <= max; }
};

// Throws vsgrasp::Error "WHAT: parameter NAME must be in [MIN, MAX], got V" when v is outside r (or NaN).
void requireInRange(const std::string& what, const std::string& name, double v, ParamRange r);

}  // namespace vsgrasp
