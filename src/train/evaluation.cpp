#include "hood_cloth/train/evaluation.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>

#include "hood_cloth/model/engine.h"
#include "hood_cloth/model/model_file.h"
#include "hood_cloth/physics/jacobi_pcg.h"
#include "hood_cloth/physics/jacobi_step.h"
#include "hood_cloth/physics/newton.h"
#include "hood_cloth/physics/segment_search.h"
#include "hood_cloth/sim/simulator.h"
#include "hood_cloth/train/network.h"
#include "hood_cloth/train/torch_runtime.h"
#include "hood_cloth/train/training_data.h"

namespace hood_cloth {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

using Method = std::function<Points(Sequence&)>;

// Mean of a - b over the free vertices (m): a systematic offset, which the RMS alone does not
// tell from scatter.
Eigen::RowVector3d free_mean_difference(const ClothModel& cloth, const Points& a, const Points& b) {
  Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
  int n = 0;
  for (Eigen::Index v = 0; v < a.rows(); ++v) {
    if (cloth.is_pinned(static_cast<int>(v))) continue;
    sum += a.row(v) - b.row(v);
    ++n;
  }
  return n > 0 ? Eigen::RowVector3d(sum / n) : sum;
}

// The corrections `net` turns on (strain limit, lift out of the body at t+1) applied to `x`, a
// step of the prepared step of `s`, as Simulator::step applies them (the body's BVH at t+1 is
// built here: this is the evaluation, not the runtime).
void correct_at_next(const Sequence& s, const NetworkSolverConfig& net,
                     const PhysicsParams& physics, Points& x) {
  const BodyFrames& body = s.step_inputs().body;
  std::optional<TriangleBVH> next;
  if (body.at_next != nullptr && body.faces != nullptr && body.faces->rows() > 0) {
    next.emplace(*body.at_next, *body.faces);
  }
  correct_network_step(s.cloth(), net, physics, next ? &*next : nullptr, x);
}

}  // namespace

EvalResult evaluate(const TrainConfig& config, const std::string& model_path, std::ostream* log,
                    std::vector<JointMotion> motions) {
  const auto say = [&](const std::string& s) {
    if (log != nullptr) *log << "[hood_eval] " << s << std::endl;
  };
  configure_torch_runtime(config.threads);
  const ModelData model = load_model(model_path);
  NetworkPredictor predictor(model);
  const TrainingData data(config.eval.garments, model.config, skinning_options(config),
                          std::move(motions));
  std::vector<int> held_out = data.motion_indices(true);
  if (held_out.empty()) throw TrainError("hood_eval: the default scene has no held-out motions");
  if (!config.eval.motions.empty()) {
    std::vector<int> chosen;
    for (const std::string& name : config.eval.motions) {
      const auto it = std::find_if(held_out.begin(), held_out.end(),
                                   [&](int m) { return data.motions()[m].name == name; });
      if (it == held_out.end()) {
        std::string known;
        for (int m : held_out) known += " " + data.motions()[m].name;
        throw TrainError(
            fmt::format("hood_eval: '{}' is not a held-out motion (held out:{})", name, known));
      }
      chosen.push_back(*it);
    }
    held_out = chosen;
  }
  NewtonSolver newton;
  // Newton stopped after k iterations: the run-time / error ladder of the reference solver.
  std::vector<std::pair<std::string, NewtonSolver>> truncated;
  for (int k : {1, 2, 3, 5}) {
    NewtonOptions o;
    o.max_iterations = k;
    truncated.emplace_back(fmt::format("newton_{}", k), NewtonSolver(o));
  }
  // K Newton iterations from the network's step, one solver per K.
  std::vector<std::pair<std::string, NewtonSolver>> refiners;
  for (int k : config.eval.refine_iterations) {
    NewtonOptions o;
    o.max_iterations = k;
    refiners.emplace_back(fmt::format("network_newton_{}", k), NewtonSolver(o));
  }
  // The same with the contact refresh after the iterations (rollouts only).
  std::vector<std::pair<std::string, NewtonSolver>> refreshed;
  for (int k :
       config.eval.refine_contact_rounds > 0 ? config.eval.refine_iterations : std::vector<int>{}) {
    NewtonOptions o;
    o.max_iterations = k;
    o.contact_rounds = config.eval.refine_contact_rounds;
    refreshed.emplace_back(fmt::format("network_newton_{}_refresh", k), NewtonSolver(o));
  }
  // The network's step corrected as the scene keys solver.lift_out_of_body and
  // solver.strain_limit correct it: lifted out of the body, and also stretch-limited.
  std::vector<std::pair<std::string, NetworkSolverConfig>> corrected(2);
  corrected[0].first = "network_lifted";
  corrected[0].second.lift_out_of_body = true;
  corrected[1].first = "network_limited_lifted";
  corrected[1].second.lift_out_of_body = true;
  corrected[1].second.strain_limit = config.eval.strain_limit;
  // K iterations of the Jacobi-preconditioned conjugate gradients, one smoother per K: from the
  // network's line-searched step and, as the control, from coasting.
  std::vector<std::pair<int, JacobiPcg>> smoothers;
  for (int k : config.eval.smoothing_iterations) {
    JacobiPcgOptions o;
    o.iterations = k;
    smoothers.emplace_back(k, JacobiPcg(o));
  }
  // The product's runtime (parity with the libtorch network: test_train EngineParity).
  InferenceEngine engine(model);

  EvalResult result;
  result.model_path = model_path;
  result.blas = blas_runtime();
  say(describe(result.blas));
  for (size_t g = 0; g < data.garments().size(); ++g) {
    const TrainingGarment& garment = data.garments()[g];
    for (int m : held_out) {
      EvalCase c;
      c.garment = garment.name;
      c.motion = data.motions()[m].name;
      c.garment_held_out = std::find(config.garments.begin(), config.garments.end(),
                                     garment.name) == config.garments.end();
      SequenceStart start;
      start.garment = static_cast<int>(g);
      start.motion = m;
      start.frame = 0;
      start.material = garment.material;
      start.settle = false;
      start.training_protocol = false;
      const int frames = std::min(config.eval.rollout_frames, data.sequence_length(garment, m) - 1);
      const int samples = std::min(config.eval.one_step_samples, frames);
      std::vector<int> sample_frames;
      for (int i = 0; i < samples; ++i) {
        sample_frames.push_back(static_cast<int>((i + 0.5) * frames / samples));
      }
      say(fmt::format("{} on {}: Newton reference, {} frames", c.garment, c.motion, frames));

      // The Newton rollout, with one-step comparisons at the sample frames.
      std::mt19937_64 rng(0);
      std::vector<Points> reference;
      std::map<std::string, std::vector<double>> ratios, gaps;
      std::map<std::string, std::pair<double, int>> sq;
      std::vector<std::string> one_step_methods{"network", "network_line_search"};
      for (const auto& named : corrected) one_step_methods.push_back(named.first);
      for (const auto& [k, smoother] : smoothers) {
        one_step_methods.push_back(fmt::format("network_ls_pcg_{}", k));
      }
      for (const auto& [k, smoother] : smoothers)
        one_step_methods.push_back(fmt::format("pcg_{}", k));
      one_step_methods.insert(one_step_methods.end(), {"coasting", "jacobi"});
      for (const auto& t : truncated) one_step_methods.push_back(t.first);
      for (const auto& r : refiners) one_step_methods.push_back(r.first);
      std::map<std::string, std::vector<double>> step_ms;
      std::map<std::string, std::pair<NewtonReport, int>> step_counts;  // Newton: sum, steps
      RolloutStats newton_stats;
      newton_stats.method = "newton";
      newton_stats.frames = frames;
      double inside = 0, vertex_frames = 0;
      Points jacobi_displacement;
      SegmentSearch segment_search;
      {
        Sequence ref(data, start, config.physics, config.dt, config.settle_dt, rng);
        reference.push_back(ref.x_curr());
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 0; k < frames; ++k) {
          ref.prepare_step();
          const double in_frame =
              count_inside(ref.x_curr(), ref.body_bvh(), config.physics.contact_search_radius);
          inside += in_frame;
          vertex_frames += static_cast<double>(ref.x_curr().rows());
          newton_stats.max_inside_share = std::max(
              newton_stats.max_inside_share, in_frame / static_cast<double>(ref.x_curr().rows()));
          Points x = ref.coasting_step();
          newton.solve(ref.potential(), ref.step_inputs(), x);
          if (std::find(sample_frames.begin(), sample_frames.end(), k) != sample_frames.end()) {
            const IncrementalPotential& pot = ref.potential();
            const double e_star = pot.value(x);
            const Points x_in = ref.coasting_step();
            const double denom = pot.value(x_in) - e_star;
            std::map<std::string, Points> candidates{{"coasting", x_in}};
            step_ms["coasting"].push_back(0.0);
            const auto timed = [&](const std::string& name, const std::function<void(Points&)>& f) {
              Points y = x_in;
              const auto s0 = std::chrono::steady_clock::now();
              f(y);
              step_ms[name].push_back(
                  std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0)
                      .count());
              candidates[name] = std::move(y);
            };
            timed("network", [&](Points& y) {
              std::vector<Points> out;
              engine.predict({ref.graph_input()}, &out);
              y = out.front();
            });
            // The network's step with the potential's line search from coasting
            // (physics/segment_search.h), timed as the prediction plus the search.
            timed("network_line_search", [&](Points& y) {
              y = candidates.at("network");
              segment_search.run(pot, x_in, &y);
            });
            step_ms["network_line_search"].back() += step_ms["network"].back();
            // K smoothing iterations from the line-searched step (timed with the prediction and
            // the search) and from coasting (physics/jacobi_pcg.h).
            for (auto& [iterations, smoother] : smoothers) {
              const std::string name = fmt::format("network_ls_pcg_{}", iterations);
              timed(name, [&, sm = &smoother](Points& y) {
                y = candidates.at("network_line_search");
                sm->run(pot, ref.graph_input().graph->jacobi_coefficients, &y);
              });
              step_ms[name].back() += step_ms["network_line_search"].back();
              timed(fmt::format("pcg_{}", iterations), [&, sm = &smoother](Points& y) {
                sm->run(pot, ref.graph_input().graph->jacobi_coefficients, &y);
              });
            }
            // The network's step corrected (lifted out of the body, stretch limited), timed as
            // the prediction plus the corrections.
            for (const auto& [name, net] : corrected) {
              timed(name, [&, net = &net](Points& y) {
                y = candidates.at("network");
                correct_at_next(ref, *net, config.physics, y);
              });
              step_ms[name].back() += step_ms["network"].back();
            }
            // One Jacobi iteration of the stretch, bending and gravity terms from coasting
            // (physics/jacobi_step.h): no learning, about one gradient evaluation's cost.
            timed("jacobi", [&](Points& y) {
              const GarmentStepInput in = ref.graph_input();
              jacobi_step(*in.graph->geometry, in.graph->jacobi_coefficients, in.material, *in.mass,
                          config.physics.thickness, config.physics.gravity, in.dt, y,
                          &jacobi_displacement);
              for (int v = 0; v < y.rows(); ++v) {
                if (in.graph->node_type[static_cast<size_t>(v)] != kNodePinned) {
                  y.row(v) += jacobi_displacement.row(v);
                }
              }
            });
            const auto add_solver_work = [&](const std::string& name, const NewtonReport& report) {
              auto& [sum, steps] = step_counts[name];
              sum.add_counts(report);
              ++steps;
            };
            for (auto& [name, solver] : truncated) {
              timed(name, [&](Points& y) {
                add_solver_work(name, solver.solve(pot, ref.step_inputs(), y));
              });
            }
            // The network's step as Newton's starting point: K iterations from the prediction
            // above, timed as the prediction's time plus the iterations'.
            for (auto& [name, solver] : refiners) {
              timed(name, [&](Points& y) {
                y = candidates.at("network");
                if (y.allFinite()) {  // else r is NaN
                  add_solver_work(name, solver.solve(pot, ref.step_inputs(), y));
                }
              });
              step_ms[name].back() += step_ms["network"].back();
            }
            std::string line = fmt::format("  frame {:>4}: E(coast) - E* = {:.3e} J", k, denom);
            for (const auto& [name, xc] : candidates) {
              double r = kNaN;
              if (denom > 1e-12 * std::max(1.0, std::abs(e_star)) && xc.allFinite()) {
                r = (pot.value(xc) - e_star) / denom;
                ratios[name].push_back(r);
                gaps[name].push_back(denom);
              }
              const auto [s2, n] = free_squared_distance(ref.cloth(), xc, x);
              sq[name].first += s2;
              sq[name].second += n;
              const Eigen::RowVector3d bias = 1e3 * free_mean_difference(ref.cloth(), xc, x);
              line += fmt::format(" | {} r {:.3g} rms {:.2f} mm (mean {:+.2f} {:+.2f} {:+.2f})",
                                  name, r, n > 0 ? 1e3 * std::sqrt(s2 / n) : kNaN, bias.x(),
                                  bias.y(), bias.z());
            }
            say(line);
          }
          newton_stats.max_edge_strain =
              std::max(newton_stats.max_edge_strain, max_edge_strain(ref.cloth(), x));
          ref.finish_step(x);
          reference.push_back(ref.x_curr());
        }
        newton_stats.seconds_per_frame =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / frames;
      }
      newton_stats.inside_share = vertex_frames > 0 ? inside / vertex_frames : 0;
      newton_stats.compare_frames = config.eval.compare_frames;
      newton_stats.rms_to_newton_mm.assign(config.eval.compare_frames.size(), 0.0);
      for (const std::string& name : one_step_methods) {
        OneStepStats s;
        s.method = name;
        s.samples = static_cast<int>(ratios[name].size());
        s.median_r = percentile(ratios[name], 0.5);
        s.p90_r = percentile(ratios[name], 0.9);
        s.rms_mm = sq[name].second > 0 ? 1e3 * std::sqrt(sq[name].first / sq[name].second) : kNaN;
        s.median_ms = percentile(step_ms[name], 0.5);
        if (const auto it = step_counts.find(name); it != step_counts.end()) {
          const auto& [sum, steps] = it->second;
          s.mean_iterations = static_cast<double>(sum.iterations) / steps;
          s.mean_factorizations = static_cast<double>(sum.factorizations) / steps;
          s.mean_projected_iterations = static_cast<double>(sum.projected_iterations) / steps;
          s.mean_line_search_trials = static_cast<double>(sum.line_search_trials) / steps;
        }
        s.sample_r = ratios[name];
        s.sample_gap_j = gaps[name];
        c.one_step.push_back(s);
      }

      // Rollouts of the network and the baselines from the same start: Newton stopped after K
      // iterations from coasting (newton_K) and from the network's step (network_newton_K; a
      // non-finite prediction is returned as it is).
      const Method network = [&](Sequence& s) {
        return predictor.predict({s.graph_input()}).front();
      };
      const Method coasting = [](Sequence& s) { return s.coasting_step(); };
      const auto truncated_from = [](NewtonSolver* solver, Method first) -> Method {
        return [solver, first](Sequence& s) {
          Points x = first(s);
          if (x.allFinite()) solver->solve(s.potential(), s.step_inputs(), x);
          return x;
        };
      };
      const Method network_line_search = [&segment_search, network](Sequence& s) {
        Points x = network(s);
        segment_search.run(s.potential(), s.coasting_step(), &x);
        return x;
      };
      std::vector<std::pair<std::string, Method>> methods{
          {"network", network}, {"network_line_search", network_line_search}};
      for (const auto& [name, net] : corrected) {
        methods.emplace_back(name, [&config, network, net = &net](Sequence& s) {
          Points x = network(s);
          if (x.allFinite()) correct_at_next(s, *net, config.physics, x);
          return x;
        });
      }
      for (auto& [k, smoother] : smoothers) {
        methods.emplace_back(fmt::format("network_ls_pcg_{}", k),
                             [sm = &smoother, network_line_search](Sequence& s) {
                               Points x = network_line_search(s);
                               sm->run(s.potential(), s.graph_input().graph->jacobi_coefficients,
                                       &x);
                               return x;
                             });
      }
      methods.emplace_back("coasting", coasting);
      for (auto& [k, smoother] : smoothers) {
        methods.emplace_back(fmt::format("pcg_{}", k), [sm = &smoother, coasting](Sequence& s) {
          Points x = coasting(s);
          sm->run(s.potential(), s.graph_input().graph->jacobi_coefficients, &x);
          return x;
        });
      }
      for (auto& [name, solver] : truncated) {
        methods.emplace_back(name, truncated_from(&solver, coasting));
      }
      for (auto& [name, solver] : refiners) {
        methods.emplace_back(name, truncated_from(&solver, network));
      }
      for (auto& [name, solver] : refreshed) {
        methods.emplace_back(name, [solver = &solver, network](Sequence& s) {
          Points x = network(s);
          if (!x.allFinite()) return x;
          // Refreshed against the body at t+1, as Simulator::step does.
          const BodyFrames& body = s.step_inputs().body;
          std::optional<TriangleBVH> next;
          if (body.at_next != nullptr && body.faces != nullptr && body.faces->rows() > 0) {
            next.emplace(*body.at_next, *body.faces);
          }
          solve_with_contact_refresh(*solver, s.mutable_potential(), s.step_inputs(),
                                     next ? &*next : nullptr, x);
          return x;
        });
      }
      for (const auto& [name, method] : methods) {
        say(fmt::format("{} on {}: {} rollout", c.garment, c.motion, name));
        RolloutStats r;
        r.method = name;
        r.frames = frames;
        r.compare_frames = config.eval.compare_frames;
        r.rms_to_newton_mm.assign(r.compare_frames.size(), kNaN);
        Sequence seq(data, start, config.physics, config.dt, config.settle_dt, rng);
        double in = 0, vf = 0;
        const auto t0 = std::chrono::steady_clock::now();
        int k = 0;
        for (; k < frames; ++k) {
          try {
            seq.prepare_step();
          } catch (const PhysicsError&) {
            break;  // non-finite state
          }
          const double in_frame =
              count_inside(seq.x_curr(), seq.body_bvh(), config.physics.contact_search_radius);
          in += in_frame;
          vf += static_cast<double>(seq.x_curr().rows());
          r.max_inside_share =
              std::max(r.max_inside_share, in_frame / static_cast<double>(seq.x_curr().rows()));
          const Points x = method(seq);
          if (!x.allFinite()) break;
          r.max_edge_strain = std::max(r.max_edge_strain, max_edge_strain(seq.cloth(), x));
          seq.finish_step(x);
          for (size_t i = 0; i < r.compare_frames.size(); ++i) {
            if (r.compare_frames[i] == k + 1) {
              const auto [s2, n] =
                  free_squared_distance(seq.cloth(), seq.x_curr(), reference[k + 1]);
              r.rms_to_newton_mm[i] = n > 0 ? 1e3 * std::sqrt(s2 / n) : kNaN;
            }
          }
        }
        r.nonfinite_frames = frames - k;
        r.inside_share = vf > 0 ? in / vf : 0;
        r.seconds_per_frame =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
            std::max(1, k);
        c.rollouts.push_back(r);
      }
      c.rollouts.push_back(newton_stats);
      result.cases.push_back(std::move(c));
    }
  }
  return result;
}

std::vector<EnergySplit> energy_split(const EvalResult& result) {
  std::vector<std::string> garments, methods;
  const auto add = [](std::vector<std::string>& v, const std::string& x) {
    if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
  };
  for (const EvalCase& c : result.cases) {
    add(garments, c.garment);
    for (const OneStepStats& s : c.one_step) add(methods, s.method);
  }
  std::vector<EnergySplit> out;
  for (const std::string& g : garments) {
    // Pooled samples of one method over the garment's cases: (gap J, r).
    const auto pooled = [&](const std::string& method) {
      std::vector<std::pair<double, double>> v;
      for (const EvalCase& c : result.cases) {
        if (c.garment != g) continue;
        for (const OneStepStats& s : c.one_step) {
          if (s.method != method) continue;
          for (size_t i = 0; i < s.sample_r.size() && i < s.sample_gap_j.size(); ++i) {
            v.emplace_back(s.sample_gap_j[i], s.sample_r[i]);
          }
        }
      }
      return v;
    };
    std::vector<double> coast_gaps;
    for (const auto& [gap, r] : pooled("coasting")) coast_gaps.push_back(gap);
    if (coast_gaps.empty()) continue;
    const double threshold = percentile(coast_gaps, 0.5);
    for (const std::string& m : methods) {
      std::vector<double> low, high;
      for (const auto& [gap, r] : pooled(m)) (gap < threshold ? low : high).push_back(r);
      if (low.empty() && high.empty()) continue;
      EnergySplit e;
      e.garment = g;
      e.method = m;
      e.threshold_j = threshold;
      e.low_samples = static_cast<int>(low.size());
      e.high_samples = static_cast<int>(high.size());
      e.low_median_r = percentile(low, 0.5);
      e.high_median_r = percentile(high, 0.5);
      out.push_back(e);
    }
  }
  return out;
}

std::string eval_json(const EvalResult& r) {
  nlohmann::json j;
  j["model"] = r.model_path;
  j["blas"] = to_json(r.blas);
  j["cases"] = nlohmann::json::array();
  for (const EvalCase& c : r.cases) {
    nlohmann::json jc{
        {"garment", c.garment}, {"motion", c.motion}, {"garment_held_out", c.garment_held_out}};
    for (const OneStepStats& s : c.one_step) {
      jc["one_step"][s.method] = {{"samples", s.samples},
                                  {"median_r", s.median_r},
                                  {"p90_r", s.p90_r},
                                  {"rms_mm", s.rms_mm},
                                  {"median_ms", s.median_ms},
                                  {"mean_iterations", s.mean_iterations},
                                  {"mean_factorizations", s.mean_factorizations},
                                  {"mean_projected_iterations", s.mean_projected_iterations},
                                  {"mean_line_search_trials", s.mean_line_search_trials},
                                  {"sample_r", s.sample_r},
                                  {"sample_gap_j", s.sample_gap_j}};
    }
    for (const RolloutStats& s : c.rollouts) {
      nlohmann::json rms;
      for (size_t i = 0; i < s.compare_frames.size(); ++i) {
        rms[std::to_string(s.compare_frames[i])] = s.rms_to_newton_mm[i];
      }
      jc["rollout"][s.method] = {{"frames", s.frames},
                                 {"nonfinite_frames", s.nonfinite_frames},
                                 {"inside_share", s.inside_share},
                                 {"max_inside_share", s.max_inside_share},
                                 {"max_edge_strain", s.max_edge_strain},
                                 {"rms_to_newton_mm", rms},
                                 {"seconds_per_frame", s.seconds_per_frame}};
    }
    j["cases"].push_back(jc);
  }
  j["energy_split"] = nlohmann::json::array();
  for (const EnergySplit& e : energy_split(r)) {
    j["energy_split"].push_back({{"garment", e.garment},
                                 {"method", e.method},
                                 {"threshold_j", e.threshold_j},
                                 {"low_samples", e.low_samples},
                                 {"low_median_r", e.low_median_r},
                                 {"high_samples", e.high_samples},
                                 {"high_median_r", e.high_median_r}});
  }
  return j.dump(2);
}

std::string eval_table(const EvalResult& r) {
  const auto num = [](double v, int prec) {
    return std::isfinite(v) ? fmt::format("{:.{}f}", v, prec) : std::string("-");
  };
  std::string out;
  for (const EvalCase& c : r.cases) {
    out += fmt::format("\n{} ({}) on {}\n", c.garment,
                       c.garment_held_out ? "held-out garment" : "training garment", c.motion);
    out += fmt::format(
        "  one step vs Newton optimum   {:>10} {:>10} {:>10} {:>8} {:>10} {:>6} {:>6} {:>6} "
        "{:>6}\n",
        "median r", "p90 r", "RMS mm", "samples", "ms/step", "iter", "fact", "proj", "ls");
    for (const OneStepStats& s : c.one_step) {
      out +=
          fmt::format("    {:<26} {:>10} {:>10} {:>10} {:>8} {:>10} {:>6} {:>6} {:>6} {:>6}\n",
                      s.method, num(s.median_r, 4), num(s.p90_r, 4), num(s.rms_mm, 3), s.samples,
                      num(s.median_ms, 2), num(s.mean_iterations, 2), num(s.mean_factorizations, 2),
                      num(s.mean_projected_iterations, 2), num(s.mean_line_search_trials, 2));
    }
    std::string head = fmt::format("  rollout ({} frames)         {:>8} {:>9} {:>9} {:>10}",
                                   c.rollouts.empty() ? 0 : c.rollouts.front().frames, "NaN fr",
                                   "inside %", "max in %", "max strain");
    if (!c.rollouts.empty()) {
      for (int f : c.rollouts.front().compare_frames)
        head += fmt::format(" {:>9}", fmt::format("mm@{}", f));
    }
    out += head + fmt::format(" {:>9}\n", "s/frame");
    for (const RolloutStats& s : c.rollouts) {
      std::string line = fmt::format("    {:<26} {:>8} {:>9} {:>9} {:>10}", s.method,
                                     s.nonfinite_frames, num(100 * s.inside_share, 3),
                                     num(100 * s.max_inside_share, 2), num(s.max_edge_strain, 4));
      for (double v : s.rms_to_newton_mm) line += fmt::format(" {:>9}", num(v, 2));
      out += line + fmt::format(" {:>9}\n", num(s.seconds_per_frame, 4));
    }
  }
  std::string garment;
  for (const EnergySplit& e : energy_split(r)) {
    if (e.garment != garment) {
      garment = e.garment;
      out += fmt::format(
          "\n{}, every motion pooled: one-step r split at the median energy at stake, "
          "E(coast) - E* = {:.3e} J\n  {:<28} {:>14} {:>8} {:>14} {:>8}\n",
          e.garment, e.threshold_j, "method", "below: med r", "samples", "above: med r", "samples");
    }
    out += fmt::format("    {:<26} {:>14} {:>8} {:>14} {:>8}\n", e.method, num(e.low_median_r, 4),
                       e.low_samples, num(e.high_median_r, 4), e.high_samples);
  }
  return out;
}

std::string eval_one_step_csv(const EvalResult& r) {
  std::string out =
      "garment,garment_held_out,motion,method,samples,median_r,p90_r,rms_mm,median_ms,"
      "mean_iterations,mean_factorizations,mean_projected_iterations,mean_line_search_trials\n";
  for (const EvalCase& c : r.cases) {
    for (const OneStepStats& s : c.one_step) {
      out += fmt::format("{},{},{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n",
                         c.garment, c.garment_held_out ? 1 : 0, c.motion, s.method, s.samples,
                         s.median_r, s.p90_r, s.rms_mm, s.median_ms, s.mean_iterations,
                         s.mean_factorizations, s.mean_projected_iterations,
                         s.mean_line_search_trials);
    }
  }
  return out;
}

}  // namespace hood_cloth
