// The summary of a campaign's records: counts by kind and channel, the Clopper-Pearson bound,
// the worst sample, and what the bound is and is not (campaign.hpp).
#include <cmath>
#include <limits>
#include <sstream>

#include "formats/format.hpp"
#include "helisynth/campaign.hpp"
#include "helisynth/error.hpp"

namespace helisynth {

using nlohmann::json;

namespace {

double record_ratio(const json& r) {
  const auto it = r.find("worst_ratio");
  return it == r.end() || it->is_null() ? std::numeric_limits<double>::infinity() : it->get<double>();
}

}  // namespace

CampaignTally::CampaignTally(const json& header) {
  s_.beta = header.at("beta").get<double>();
  s_.source_kind = header.at("source").get<std::string>();
}

void CampaignTally::add(const json& r) {
  ++s_.samples;
  if (!r.value("decided", false)) {
    ++s_.undecided;
  } else if (!r.value("constraints_held", false)) {
    ++s_.violations;
  }
  if (r.value("off_nominal", json(false)) == true) ++s_.off_nominal;
  const json f = r.value("failure", json(nullptr));
  if (f.is_object()) {
    const std::string kind = f.value("kind", "");
    ++s_.by_kind[kind];
    const std::string channel = f.value("channel", "");
    ++s_.by_channel[kind + (channel.empty() ? "" : "/" + channel)];
  } else if (!r.value("error", json(nullptr)).is_null()) {
    ++s_.by_kind["error"];
  }
  const double ratio = record_ratio(r);
  if (!s_.worst_index || ratio > worst_) {
    worst_ = ratio;
    s_.worst_index = r.at("index").get<std::size_t>();
    s_.worst = r;
  }
}

CampaignSummary CampaignTally::finish() const {
  CampaignSummary s = s_;
  // A sample without a verdict counts as a violation: the bound covers both.
  if (s.samples > 0) s.bound = clopper_pearson_upper(s.violations + s.undecided, s.samples, s.beta);
  return s;
}

CampaignSummary summarise_campaign(const json& header, const std::vector<json>& records) {
  CampaignTally tally(header);
  for (const json& r : records) tally.add(r);
  return tally.finish();
}

json to_json(const CampaignSummary& s) {
  return {{"samples", s.samples},
          {"violations", s.violations},
          {"undecided", s.undecided},
          {"off_nominal", s.off_nominal},
          {"by_kind", s.by_kind},
          {"by_channel", s.by_channel},
          {"confidence", 1.0 - s.beta},
          {"beta", s.beta},
          {"bound", s.bound},
          {"worst_index", s.worst_index ? json(*s.worst_index) : json(nullptr)},
          {"worst", s.worst},
          {"statement", summary_statement(s)}};
}

std::string summary_statement(const CampaignSummary& s) {
  std::string text =
      "With confidence " + detail::num6(1.0 - s.beta) + ", the probability that one sample drawn from the declared "
      "distribution (independent uniform draws over the stated ranges) violates a constraint or ends without a "
      "verdict is at most " + detail::num6(s.bound) + ". This is a statement about that distribution, not a proof "
      "for every point of the box.";
  if (s.source_kind == "problem") {
    text += " The gains come from a problem file, not a certificate: every result is empirical.";
  } else if (s.off_nominal > 0) {
    text += " " + std::to_string(s.off_nominal) + " of " + std::to_string(s.samples) +
            " samples had the plant off nominal or a disturbance: the certificate proves nothing there, so their "
            "results are empirical.";
  }
  return text;
}

std::string summary_text(const CampaignSummary& s) {
  std::ostringstream o;
  o << "campaign: " << s.samples << " samples, " << s.violations << " violated a constraint";
  if (s.undecided > 0) o << ", " << s.undecided << " without a verdict";
  o << "\n";
  for (const auto& [channel, count] : s.by_channel) o << "  " << channel << ": " << count << "\n";
  if (s.by_kind.count("error")) o << "  error: " << s.by_kind.at("error") << "\n";
  o << "  Clopper-Pearson bound at confidence " << detail::num6(1.0 - s.beta) << ": p <= " << detail::num6(s.bound)
    << "\n";
  if (s.worst_index) {
    const json& ratio = s.worst.at("worst_ratio");
    o << "  worst sample " << *s.worst_index << ": worst constraint ratio "
      << (ratio.is_null() ? std::string("inf") : detail::num6(ratio.get<double>())) << ", values "
      << s.worst.at("values").dump() << "\n";
  }
  o << "  " << summary_statement(s) << "\n";
  return o.str();
}

}  // namespace helisynth
