// CSV form of a sweep's records: columns from the header facts, fields, lines (sweep_file.hpp).
#include <algorithm>
#include <map>
#include <utility>

#include "helisynth/closed_loop.hpp"
#include "helisynth/sweep_file.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

void flatten(const json& value, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) flatten(it.value(), prefix + "." + it.key(), out);
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) flatten(value[i], prefix + "." + std::to_string(i), out);
  } else {
    out.emplace_back(prefix, value);
  }
}

// Every column of a replay summary (a summary with a failure, so that failure.* are there).
std::vector<std::string> replay_columns() {
  SimulationSummary s;
  s.failure = Failure{};
  s.max_attitude_ratio = Eigen::Vector2d::Zero();  // two columns, empty without an attitude box
  s.max_actuator_ratio = ActuatorRatio{};  // four columns, empty without actuator limits
  s.empirical = true;                      // empty for a nominal replay
  std::vector<std::pair<std::string, json>> flat;
  flatten(to_json(s), "replay", flat);
  std::vector<std::string> names;
  for (const auto& f : flat) names.push_back(f.first);
  return names;
}

// The entries of "eps" a record holds: one column each.
// Eight for either form (eps.6, eps.7 stay empty for the paper form's six multipliers).
std::size_t eps_columns(const json& /*header*/) { return kMaxEpsilon; }

}  // namespace

std::vector<std::string> csv_columns(const json& header) {
  std::vector<std::string> columns{"index"};
  for (const json& axis : header.at("axes")) columns.push_back(axis.at("key").get<std::string>());
  for (const char* c : {"status", "t", "gamma"}) columns.emplace_back(c);
  for (std::size_t i = 0; i < eps_columns(header); ++i) columns.push_back("eps." + std::to_string(i));
  for (const char* c : {"M1", "M2", "L1_norm", "L2_norm", "warm", "newton", "seconds", "error"}) columns.emplace_back(c);
  if (header.at("replay").get<bool>()) {
    for (const std::string& c : replay_columns()) columns.push_back(c);
  }
  return columns;
}

std::string csv_field(const json& value) {
  std::string text;
  if (value.is_null()) return text;
  text = value.is_string() ? value.get<std::string>() : value.dump();
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

std::string csv_line(const json& record, const std::vector<std::string>& columns) {
  std::vector<std::pair<std::string, json>> flat;
  for (auto it = record.begin(); it != record.end(); ++it) {
    if (it.key() == "values") {
      for (auto v = it->begin(); v != it->end(); ++v) flat.emplace_back(v.key(), v.value());
    } else {
      flatten(it.value(), it.key(), flat);
    }
  }
  std::map<std::string, json> by_name(flat.begin(), flat.end());
  std::string line;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c) line += ',';
    const auto it = by_name.find(columns[c]);
    if (it != by_name.end()) line += csv_field(it->second);
  }
  return line + "\n";
}

std::vector<std::string> parse_csv_line(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

std::string index_list(std::vector<std::size_t> indices, std::size_t limit) {
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  std::string out;
  std::size_t items = 0;
  for (std::size_t i = 0; i < indices.size();) {
    std::size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    if (items == limit) return out + ", ...";
    out += (out.empty() ? "" : ", ") + std::to_string(indices[i]);
    if (j > i) out += "-" + std::to_string(indices[j]);
    ++items;
    i = j + 1;
  }
  return out;
}

std::string file_head(const json& header, bool csv) {
  if (!csv) return header.dump() + "\n";
  const std::vector<std::string> columns = csv_columns(header);
  std::string row;
  for (std::size_t c = 0; c < columns.size(); ++c) row += (c ? "," : "") + csv_field(columns[c]);
  return "# " + header.dump() + "\n" + row + "\n";
}

}  // namespace helisynth
