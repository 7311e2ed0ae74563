#pragma once
// The one NLopt wrapper of the learner: minimisation of a function of a parameter vector, used by the
// trainer's L-BFGS stage (learn/), the SEDS fit (methods/seds/) and the LPV-DS Lyapunov step
// (methods/lpvds/). It lives in core/ because all of them may include from here. No caller sees NLopt.
#include <functional>
#include <string>
#include <vector>

#include "andp/core/types.hpp"

namespace andp {

struct NloptSettings {
  std::string algorithm = "LD_LBFGS";  // an NLopt algorithm name (nlopt_algorithm_from_string), e.g. LD_MMA
  std::string name = "lbfgs";          // prefix of the stop reasons ("lbfgs: max evaluations")
  int max_evals = 300;                 // NLopt's maxeval (> 0)
  bool hard_eval_limit = false;       // NLopt may evaluate once more than maxeval; true makes it a hard limit
  double ftol_rel = 0, xtol_rel = 0;  // 0 = off
  Vec lower, upper;                   // box bounds (empty = unbounded), as many entries as x
  // Inequality constraints c(x) <= 0 (for algorithms that take them, e.g. LN_COBYLA), each with its
  // tolerance; the gradient argument is nullptr for derivative-free algorithms.
  std::vector<std::function<double(const double* x, double* grad)>> inequalities;
  double constraint_tolerance = 0;
};

// Value at x (n entries); the gradient into grad unless grad is nullptr. Setting *stop ends the run after
// this evaluation (NLopt's forced stop; the value is discarded).
using NloptFunction = std::function<double(const double* x, double* grad, bool* stop)>;

struct NloptOutcome {
  Vec x;                        // NLopt's final point (its best, also when it stopped with an exception)
  int evaluations = 0;          // calls of the function (one refused by hard_eval_limit is not counted)
  bool stop_requested = false;  // the function set *stop
  bool forced = false;          // NLopt ended with a forced stop (the hard limit or the function's request)
  std::string stop_reason;      // "<name>: max evaluations", "<name>: converged (ftol)", ...
};

// Minimises f from x0. Throws std::invalid_argument for an unknown algorithm or bounds of the wrong size.
NloptOutcome nlopt_minimize(const NloptFunction& f, const Vec& x0, const NloptSettings& settings);

}  // namespace andp
