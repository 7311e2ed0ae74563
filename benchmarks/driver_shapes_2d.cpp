// 2-D benchmark on synthetic LASA-like shapes: ANDP against the behaviour-cloning baseline and SEDS.
// Each job trains one method on 4 demos of one shape (one seed), scores it on the training demos and on 3
// held-out demos of the same shape, and rolls it out from random starts in a box 3x the data's extent.
//
// The pieces live in benchmarks/shapes_2d/ (see shapes_2d.hpp); this file holds the command line and the
// spec.
#include <CLI/CLI.hpp>
#include <memory>

#include "shapes_2d/shapes_2d.hpp"
#include "support/driver.hpp"

int main(int argc, char** argv) {
  using namespace andp::bench;
  using namespace andp::bench::shapes_2d;
  CLI::App app{"2-D benchmark on synthetic shapes: ANDP vs behaviour cloning vs SEDS vs LPV-DS"};
  DriverOptions options;
  return run_driver(argc, argv, app, options, [&](const DriverOptions& o) {
    auto s = std::make_shared<Settings>(make_settings(o.quick));
    auto jobs = std::make_shared<std::vector<Job>>(make_jobs(*s));
    DriverSpec spec;
    spec.name = "shapes_2d";
    spec.title = "2-D synthetic shapes: ANDP, behaviour cloning, SEDS, LPV-DS and a DMP";
    spec.config = settings_json(*s);
    spec.num_jobs = static_cast<int>(jobs->size());
    spec.may_shard = true;
    spec.run_job = [s, jobs, &o](int k) { return run_job(*s, (*jobs)[k], o); };
    spec.summarize = [s, base_seed = o.seed](const std::vector<nlohmann::json>& records,
                                             const nlohmann::json&,
                                             Report& report) { summarize(*s, base_seed, records, report); };
    return spec;
  });
}
