#pragma once
// The plant plugin kind: a sampled system with a growth bound, as SCOTS v0.2
// abstracts it (DESIGN.md 3.2). For a cell centre x and input u the plant
// gives x' = phi(x, u), the state after one sampling period, and for the cell
// radius r the reached radius r' (growth bound; zero for deterministic
// abstractions). The abstraction engine calls these from several threads, one
// PlantEvaluator per thread.
#include <sense/export.hpp>
#include <sense/plugin/plugin.hpp>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace sense {

struct PlantSettings {
  double tau = 1;  // sampling period
  int nint = 5;  // RK4 sub-steps per period (unused by one-step maps)
  // The bound of an additive disturbance, per state axis: dx = f(x, u) + w with
  // |w_i| <= disturbance[i] (one-step maps: x' = phi(x, u) + w). Empty: none. A
  // plant must fold it into its growth bound or refuse it in configure().
  std::vector<double> disturbance;
  bool disturbed() const {
    for (double w : disturbance) {
      if (w != 0) return true;
    }
    return false;
  }
};

class SENSE_API PlantEvaluator {
 public:
  virtual ~PlantEvaluator();
  // x_next = phi(x, u) over one sampling period.
  virtual void post(const double* x, const double* u, double* x_next) = 0;
  // r_next = the growth bound over one period from radius r under input u.
  // As in SCOTS, it depends on r and u only, so the engine calls it once per input.
  virtual void radius_post(const double* r, const double* u, double* r_next) = 0;
  // x_next = the state after one period under the disturbance w held over it
  // (dx = f(x, u) + w), for simulate. The default throws sense::Error: the plant
  // cannot be simulated disturbed.
  virtual void post_disturbed(const double* x, const double* u, const double* w, double* x_next);
};

// Deletes an evaluator, then lets its plugin's library go: the evaluator's code
// stays mapped until its destructor has returned.
struct PlantEvaluatorDeleter {
  std::shared_ptr<const void> library;
  void operator()(PlantEvaluator* e) const { delete e; }
};
using PlantEvaluatorPtr = std::unique_ptr<PlantEvaluator, PlantEvaluatorDeleter>;

class SENSE_API Plant : public Plugin {
 public:
  ~Plant() override;
  PluginKind kind() const final { return PluginKind::plant; }
  virtual std::size_t state_dimension() const = 0;
  virtual std::size_t input_dimension() const = 0;
  // No growth bound: every pair has the single successor cell of phi(x, u).
  virtual bool deterministic() const = 0;
  // A one-line description of the dynamics, for dump and the problem-file docs.
  virtual std::string describe() const = 0;
  // Called once before evaluators are made: sampling and the validated options.
  virtual void configure(const PlantSettings& settings, const Options& options) = 0;
  // An evaluator for one thread, which keeps the plugin's library loaded for as
  // long as it lives (it may outlive the plant object).
  PlantEvaluatorPtr evaluator() const { return PlantEvaluatorPtr(make_evaluator().release(), {library()}); }

 protected:
  virtual std::unique_ptr<PlantEvaluator> make_evaluator() const = 0;
};

}  // namespace sense
