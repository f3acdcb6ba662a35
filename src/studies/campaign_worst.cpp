// The worst-case search of a campaign (campaign.hpp): an NLopt global algorithm maximises the
// worst constraint ratio over the box (scaled to the unit cube), then a local polish (Sbplx)
// starts from the best point found; every replay, polish included, counts against --evals.
#include <algorithm>
#include <cmath>
#include <limits>

#include <nlopt.hpp>

#include "helisynth/campaign.hpp"
#include "helisynth/error.hpp"

namespace helisynth {

using nlohmann::json;

namespace {

nlopt::algorithm global_algorithm(WorstCaseAlgorithm a) {
  switch (a) {
    case WorstCaseAlgorithm::DirectL: return nlopt::GN_DIRECT_L;
    case WorstCaseAlgorithm::Crs2: return nlopt::GN_CRS2_LM;
    case WorstCaseAlgorithm::Isres: return nlopt::GN_ISRES;
    case WorstCaseAlgorithm::Mlsl: return nlopt::G_MLSL_LDS;
  }
  return nlopt::GN_DIRECT_L;
}

// The objective: each call is one replay; the best point is kept here (NLopt sees +inf as a
// large finite number, which its algorithms can compare).
class Search {
 public:
  Search(const CampaignPlan& plan, std::size_t evals) : plan_(plan), evals_(evals) {}

  std::vector<json> values_at(const std::vector<double>& x) const {
    std::vector<json> out;
    std::size_t e = 0;
    for (const Range& r : plan_.ranges()) {
      std::vector<double> v;
      for (std::size_t i = 0; i < r.lo.size(); ++i, ++e) {
        v.push_back(campaign_value(r.lo[i], r.hi[i], std::clamp(x[e], 0.0, 1.0)));
      }
      out.push_back(r.array ? json(v) : json(v.front()));
    }
    return out;
  }

  double evaluate(const std::vector<double>& x) {
    if (count_ >= evals_) throw nlopt::forced_stop();
    ++count_;
    const std::vector<json> values = values_at(x);
    json object = json::object();
    for (std::size_t a = 0; a < values.size(); ++a) object[plan_.ranges()[a].key] = values[a];
    double ratio = std::numeric_limits<double>::infinity();
    json record;
    try {
      const ClosedLoopSpec spec = plan_.spec_of(plan_.document_at(values));
      const SimulationSummary s = simulate(spec, plan_.settings_of(spec));
      ratio = worst_ratio(s);
      record = campaign_record(0, object, s, off_nominal(spec));
    } catch (const std::exception& e) {
      record = plan_.failed_record(0, e.what());
      record["values"] = object;
    }
    if (best_.values.empty() || ratio > best_.ratio) {
      best_.values = values;
      best_.ratio = ratio;
      best_.record = record;
      best_x_ = x;
    }
    return std::isfinite(ratio) ? ratio : 1e6;
  }

  std::size_t remaining() const { return evals_ - count_; }
  const std::vector<double>& best_x() const { return best_x_; }
  WorstCase result() {
    best_.evaluations = count_;
    return best_;
  }

 private:
  const CampaignPlan& plan_;
  std::size_t evals_, count_ = 0;
  WorstCase best_;
  std::vector<double> best_x_;
};

double objective(const std::vector<double>& x, std::vector<double>&, void* data) {
  return static_cast<Search*>(data)->evaluate(x);
}

void run(nlopt::opt& opt, std::vector<double> x) {
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
    // the budget is spent
  } catch (const nlopt::roundoff_limited&) {
    // the best point is kept by Search
  }
}

}  // namespace

WorstCase search_worst_case(const CampaignPlan& plan, WorstCaseAlgorithm algorithm, std::size_t evals) {
  const unsigned n = static_cast<unsigned>(plan.draws_per_sample());
  if (evals < 2) throw InputError("", "--evals must be at least 2");
  Search search(plan, evals);
  // The randomised algorithms (CRS2, ISRES, MLSL's low-discrepancy starts) are seeded.
  nlopt::srand(plan.options().seed);
  const std::size_t polish = std::max<std::size_t>(1, evals / 5);
  {
    nlopt::opt global(global_algorithm(algorithm), n);
    global.set_lower_bounds(std::vector<double>(n, 0.0));
    global.set_upper_bounds(std::vector<double>(n, 1.0));
    global.set_max_objective(objective, &search);
    global.set_maxeval(static_cast<int>(evals - polish));
    if (algorithm == WorstCaseAlgorithm::Mlsl) {
      nlopt::opt local(nlopt::LN_SBPLX, n);
      local.set_xtol_rel(1e-4);
      local.set_maxeval(static_cast<int>(std::max<std::size_t>(10, (evals - polish) / 10)));
      global.set_local_optimizer(local);
    }
    run(global, std::vector<double>(n, 0.5));
  }
  if (search.remaining() > 0 && !search.best_x().empty()) {
    nlopt::opt local(nlopt::LN_SBPLX, n);
    local.set_lower_bounds(std::vector<double>(n, 0.0));
    local.set_upper_bounds(std::vector<double>(n, 1.0));
    local.set_max_objective(objective, &search);
    local.set_maxeval(static_cast<int>(search.remaining()));
    local.set_xtol_abs(1e-9);
    local.set_initial_step(std::vector<double>(n, 0.05));
    run(local, search.best_x());
  }
  WorstCase w = search.result();
  w.problem = replayable_problem(plan, w.values);
  return w;
}

}  // namespace helisynth
