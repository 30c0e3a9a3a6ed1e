// rigcal-sim: renders recorded sessions of the glass board with ground truth (docs/simulator.md).
// Exit codes: 0 success, 2 bad input (arguments, rig or truth file, unrenderable rig), 1 other
// failures (I/O).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "rigcal/calib/experiment/experiment.h"
#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/sim/sim_scenario.h"
#include "rigcal/calib/sim/sim_session.h"
#include "rigcal/version.h"

namespace {

void add_render_command(CLI::App& app, rigcal::SimSessionOptions& opt) {
  CLI::App* render = app.add_subcommand("render", "Render a session directory and its truth.yaml");
  render->add_option("--rig", opt.rig_path, "rig.yaml")->required()->check(CLI::ExistingFile);
  render->add_option("--out", opt.out_dir, "Session directory to create")->required();
  render->add_option("--sets", opt.global_sets, "Global sets (seen by every camera)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  render->add_option("--intrinsic-sets", opt.intrinsic_sets, "Intrinsic sets per camera")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  render->add_option("--seed", opt.seed, "Random seed (same seed: byte-identical images)")
      ->capture_default_str();
  render->add_option("--truth", opt.truth_out, "Where to write truth.yaml (default SESSION/truth.yaml)");
  render
      ->add_option("--truth-in", opt.truth_in,
                   "Use the cameras' intrinsics and poses of this calibration.yaml")
      ->check(CLI::ExistingFile);
  render->add_option("--replay-rig", opt.replay_rig_out,
                     "Also write a rig.yaml whose fake cameras replay the rendered session");
  render->add_option("--noise", opt.noise_sigma, "Read noise sigma in DN")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  render->add_option("--blur", opt.blur_sigma_px, "Optics blur sigma in px")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  render->add_option("--vignetting", opt.vignetting, "Relative fall-off at the image corners (0..1)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  render->add_option("--threads", opt.threads, "Worker threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  render->add_flag("--bayer", opt.bayer, "Write BayerRG8 (RGGB) frames instead of Mono8");
  render->add_flag("--reflections", opt.reflections, "Add specular reflections (outliers)");
  render
      ->add_option("--wedge", opt.wedge_deg,
                   "Glass wedge in deg: the far face tilted about the board's y axis, a model error the "
                   "calibration does not know of (default 0: parallel faces)")
      ->capture_default_str();
  render->add_option(
      "--move-camera", opt.move_camera,
      "A camera knocked mid-session: it moves before global set --move-after (docs/simulator.md)");
  render->add_option("--move-after", opt.move_after_sets, "Global sets rendered before the move")
      ->check(CLI::NonNegativeNumber);
  render
      ->add_option_function<std::vector<double>>(
          "--move-mm",
          [&opt](const std::vector<double>& v) {
            opt.move_centre_mm = {v[0], v[1], v[2]};
          },
          "The moved camera's centre displacement X,Y,Z in mm (master frame)")
      ->delimiter(',')
      ->expected(3);
  render
      ->add_option_function<std::vector<double>>(
          "--move-deg",
          [&opt](const std::vector<double>& v) {
            opt.move_rotation_deg = {v[0], v[1], v[2]};
          },
          "The moved camera's turn X,Y,Z in deg (angle-axis, master frame)")
      ->delimiter(',')
      ->expected(3);
  render
      ->add_option("--scenario", opt.scenario,
                   "A scenario instead of the generated rig: linear-array (the rig file's cameras on a rail, "
                   "global sets only, --sets board positions, default 5; docs/simulator.md)")
      ->check(CLI::IsMember(rigcal::sim_scenario_names()));
}

struct ExperimentCommand {
  rigcal::ExperimentOptions options;
  std::string json_path;
};

void add_experiment_command(CLI::App& app, ExperimentCommand& cmd) {
  CLI::App* exp =
      app.add_subcommand("experiment", "The paper's synthetic experiment, section 4.1 (docs/experiments.md)");
  exp->add_option("--trials", cmd.options.trials, "Trials per noise level")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  exp->add_option("--views", cmd.options.views, "Board views per trial")
      ->capture_default_str()
      ->check(CLI::Range(3, 1000));
  exp->add_option("--seed", cmd.options.seed, "Random seed (same seed: same figures)")->capture_default_str();
  exp->add_option("--threads", cmd.options.threads, "Worker threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  exp->add_option("--scenario", cmd.options.scenarios, "Scenarios to run (default: all)")
      ->check(CLI::IsMember(rigcal::experiment_scenario_names()));
  exp->add_option("--noise", cmd.options.noise_px, "Noise levels in px (default 0 to 0.4 in 0.05 steps)");
  exp->add_option("--json", cmd.json_path, "Write the figures as JSON to this file");
}

void run_experiment_command(const ExperimentCommand& cmd) {
  const rigcal::ExperimentResult result = rigcal::run_experiment(cmd.options);
  for (const auto& sc : result.scenarios) std::printf("%s\n", rigcal::experiment_table(sc).c_str());
  std::printf("%d trials x %d views per noise level, seed %llu: %.1f s\n", result.trials, result.views,
              static_cast<unsigned long long>(result.seed), result.wall_s);
  if (!cmd.json_path.empty()) {
    rigcal::write_file_atomically(cmd.json_path, rigcal::experiment_to_json(result).dump(2) + "\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal-sim: simulated sessions of the glass-board rig with ground truth"};
  app.set_version_flag("--version", std::string("rigcal-sim ") + rigcal::kVersion);
  // Every subcommand's options at once: what its man page lists (docs/man/rigcal-sim.h2m).
  app.set_help_all_flag("--help-all", "Print the options of every subcommand and exit");
  app.require_subcommand(1);
  rigcal::SimSessionOptions render_opt;
  add_render_command(app, render_opt);
  ExperimentCommand experiment_cmd;
  add_experiment_command(app, experiment_cmd);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (app.got_subcommand("experiment")) run_experiment_command(experiment_cmd);
    if (app.got_subcommand("render")) {
      const CLI::App* render = app.get_subcommand("render");
      if (!render_opt.scenario.empty()) {
        if (render->count("--sets") == 0) render_opt.global_sets = 5;
        if (render->count("--intrinsic-sets") == 0) render_opt.intrinsic_sets = 0;
      }
      const rigcal::CalibrationResult truth = rigcal::render_session(render_opt);
      std::printf("rendered %zu sets into %s\n", truth.sets.size(), render_opt.out_dir.c_str());
    }
  } catch (const rigcal::FormatError& e) {
    std::fprintf(stderr, "rigcal-sim: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "rigcal-sim: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rigcal-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
