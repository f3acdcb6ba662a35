#pragma once
// tests/data/reference_forms.json (scripts/reference_lmi.py forms): reference t* of the sound,
// paper and polytopic forms by CVXOPT with CSDP as a second route, and the certified-envelope
// frontiers. Shared by the sound-form and polytopic tests.
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth::test_support {

inline nlohmann::json reference_forms() {
  std::ifstream in(std::string(HELISYNTH_SOURCE_DIR) + "/tests/data/reference_forms.json");
  return nlohmann::json::parse(in);
}

inline bool is_polytopic(const nlohmann::json& problem) {
  return problem.at("lmi").value("rate_bound", std::string("norm")) == "polytopic";
}

}  // namespace helisynth::test_support
