#include "andp/core/nlopt_minimizer.hpp"

#include <stdexcept>
#include <vector>

#include <nlopt.hpp>

namespace andp {
namespace {

struct Context {
  const NloptFunction* f;
  const NloptSettings* settings;
  int evals = 0;
  bool stop_requested = false;
};

double call(unsigned /*n*/, const double* x, double* grad, void* data) {
  auto& c = *static_cast<Context*>(data);
  if (c.settings->hard_eval_limit && c.evals >= c.settings->max_evals) throw nlopt::forced_stop();
  bool stop = false;
  const double value = (*c.f)(x, grad, &stop);
  ++c.evals;
  if (stop) {
    c.stop_requested = true;
    throw nlopt::forced_stop();
  }
  return value;
}

double call_constraint(unsigned /*n*/, const double* x, double* grad, void* data) {
  const auto& c = *static_cast<const std::function<double(const double*, double*)>*>(data);
  return c(x, grad);
}

}  // namespace

NloptOutcome nlopt_minimize(const NloptFunction& f, const Vec& x0, const NloptSettings& settings) {
  const nlopt_algorithm algorithm = nlopt_algorithm_from_string(settings.algorithm.c_str());
  if (static_cast<int>(algorithm) < 0)
    throw std::invalid_argument("nlopt_minimize: unknown NLopt algorithm '" + settings.algorithm + "'");
  if (settings.max_evals < 1) throw std::invalid_argument("nlopt_minimize: max_evals must be >= 1");
  const auto n = static_cast<unsigned>(x0.size());
  if ((settings.lower.size() != 0 && settings.lower.size() != x0.size()) ||
      (settings.upper.size() != 0 && settings.upper.size() != x0.size()))
    throw std::invalid_argument("nlopt_minimize: bounds must be empty or have " + std::to_string(n) +
                                " entries");
  Context ctx{&f, &settings};
  nlopt::opt opt(static_cast<nlopt::algorithm>(algorithm), n);
  opt.set_min_objective(call, &ctx);
  opt.set_maxeval(settings.max_evals);
  opt.set_ftol_rel(settings.ftol_rel);
  opt.set_xtol_rel(settings.xtol_rel);
  if (settings.lower.size() != 0)
    opt.set_lower_bounds(std::vector<double>(settings.lower.data(), settings.lower.data() + n));
  if (settings.upper.size() != 0)
    opt.set_upper_bounds(std::vector<double>(settings.upper.data(), settings.upper.data() + n));
  for (const auto& c : settings.inequalities)
    opt.add_inequality_constraint(call_constraint, const_cast<void*>(static_cast<const void*>(&c)),
                                  settings.constraint_tolerance);
  std::vector<double> x(x0.data(), x0.data() + n);
  double value = 0;
  NloptOutcome out;
  const std::string& name = settings.name;
  try {
    const auto code = opt.optimize(x, value);
    out.stop_reason = name + ": " +
                      (code == nlopt::MAXEVAL_REACHED ? "max evaluations"
                       : code == nlopt::FTOL_REACHED  ? "converged (ftol)"
                       : code == nlopt::XTOL_REACHED  ? "converged (xtol)"
                                                      : "converged");
  } catch (const nlopt::forced_stop&) {
    out.forced = true;
    out.stop_reason = name + (ctx.stop_requested ? ": stopped by the function" : ": max evaluations");
  } catch (const nlopt::roundoff_limited&) {
    out.stop_reason = name + ": roundoff limited";
  } catch (const std::runtime_error& e) {
    // NLopt reports a failed line search as a generic failure; its best point so far is kept.
    out.stop_reason = name + " stopped: " + e.what();
  }
  out.x = Eigen::Map<const Vec>(x.data(), static_cast<Eigen::Index>(n));
  out.evaluations = ctx.evals;
  out.stop_requested = ctx.stop_requested;
  return out;
}

}  // namespace andp
