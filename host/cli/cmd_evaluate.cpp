// facexfer evaluate: the evaluation protocols of DESIGN §5 (host/eval/protocols.h), each printed as
// a Markdown table on stdout, optionally written as Markdown and JSON files.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "host/cli/cli.h"
#include "host/eval/protocols.h"
#include "host/core/file_util.h"

namespace facexfer::cli {
namespace {

namespace fs = std::filesystem;

fs::path default_data() {
  if (const char* env = std::getenv("FACEXFER_DATA"); env && *env) return env;
  return "../shared/data";
}

Result<std::vector<float>> parse_weights(const std::string& text) {
  std::vector<float> w;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const float v = std::strtof(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v)) return error("--person-weights: '" + item + "' is not a number");
    w.push_back(v);
  }
  if (w.empty() || w.size() > 5) return error("--person-weights: give 1 to 5 comma-separated weights");
  return w;
}

int run_evaluate(const Args& args) {
  const Command& self = commands().at("evaluate");
  if (!args.positional().empty()) return usage_error(self, "unexpected argument '" + args.positional()[0] + "'");
  const std::string protocol = args.get_or("protocol", "all");
  const std::vector<std::string> known = {"double", "groundtruth", "jeeliz", "openings"};
  std::vector<std::string> run;
  if (protocol == "all") {
    run = known;
  } else if (std::find(known.begin(), known.end(), protocol) != known.end()) {
    run = {protocol};
  } else {
    return usage_error(self, "unknown --protocol '" + protocol + "' (double, groundtruth, jeeliz, openings, all)");
  }
  eval::EvalOptions o;
  const fs::path data = args.get_or("data", default_data().string());
  o.data_dir = data;
  o.ict_folder = args.get_or("source", (data / "ict-facekit").string());
  o.landmarks_dir = args.get_or("landmarks-dir", "tests/data/landmarks");
  o.quick = args.flag("quick");
  if (auto t = args.get("targets")) {
    std::stringstream ss(*t);
    for (std::string name; std::getline(ss, name, ',');)
      if (!name.empty()) o.targets.push_back(name);
    if (o.targets.empty()) return usage_error(self, "--targets: give one or more comma-separated target names");
  }
  o.transfer.smooth = args.flag("smooth");
  if (args.flag("fit-lids") && args.flag("no-fit-lids")) return usage_error(self, "--fit-lids and --no-fit-lids together");
  o.transfer.fit_lids = !args.flag("no-fit-lids");
  o.transfer.fill_tears = !args.flag("no-fill-tears");
  o.transfer.rigid_parts = !args.flag("no-rigid-parts");
  o.transfer.lids_in_front = !args.flag("no-lids-in-front");
  auto choice = parse_mapping_choice(args);
  if (!choice.ok()) return usage_error(self, choice.status().message());
  o.transfer.mapping.carry = choice->carry;
  o.transfer.mapping.displacement_map =
      choice->affine ? mapping::DisplacementMap::kAffine : mapping::DisplacementMap::kSimilarity;
  o.transfer.mapping.displacement_scale = choice->scale;
  o.peer_dir = args.get_or("peer", "");
  o.export_dir = args.get_or("export", "");
  if (auto w = args.get("person-weights")) {
    auto p = parse_weights(*w);
    if (!p.ok()) return usage_error(self, p.status().message());
    o.person_weights = *p;
  }
  if (Status s = check_outputs(args, {"json", "markdown"}, {"export"}); !s.ok()) return fail("evaluate", s);
  if (!fs::is_directory(o.ict_folder))
    return fail("evaluate", error("no ICT FaceKit folder at " + o.ict_folder.string() + " (give --source DIR)"));
  o.log = [](const std::string& line) { std::cerr << line << "\n"; };

  auto ctx = open_device(args);
  if (!ctx.ok()) return fail("evaluate", ctx.status());
  o.device = *ctx ? (*ctx)->device.get() : nullptr;

  const auto t0 = std::chrono::steady_clock::now();
  eval::EvalInputs inputs(o);
  std::string markdown = "# facexfer evaluate\n\n";
  std::string json = "{\"format\": \"facexfer-evaluate\", \"quick\": " + std::string(o.quick ? "true" : "false") +
                     ", \"protocols\": [";
  bool first = true;
  auto add = [&](const std::string& md, const std::string& js) {
    std::cout << md << "\n" << std::flush;
    markdown += md + "\n";
    json += (first ? "" : ",\n") + js;
    first = false;
  };
  for (const std::string& p : run) {
    if (p == "double") {
      auto r = eval::run_double_transfer(inputs);
      if (!r.ok()) return fail("evaluate", r.status());
      add(eval::to_markdown(*r), eval::to_json(*r));
    } else if (p == "groundtruth") {
      auto r = eval::run_groundtruth(inputs);
      if (!r.ok()) return fail("evaluate", r.status());
      add(eval::to_markdown(*r), eval::to_json(*r));
    } else if (p == "jeeliz") {
      auto r = eval::run_jeeliz(inputs);
      if (!r.ok()) return fail("evaluate", r.status());
      add(eval::to_markdown(*r), eval::to_json(*r));
    } else {
      auto r = eval::run_openings(inputs);
      if (!r.ok()) return fail("evaluate", r.status());
      add(eval::to_markdown(*r), eval::to_json(*r));
    }
  }
  const double secs = seconds_since(t0);
  json += "], \"seconds\": " + std::to_string(secs) + "}\n";
  std::cerr << "[evaluate] done in " << secs << " s\n";
  if (auto out = args.get("json"))
    if (Status s = io::write_file_atomically(*out, json); !s.ok()) return fail("evaluate", s);
  if (auto out = args.get("markdown"))
    if (Status s = io::write_file_atomically(*out, markdown); !s.ok()) return fail("evaluate", s);
  return kExitOk;
}

const Register reg(
    {"evaluate", "measure transfers against the paper and honest baselines (DESIGN §5)",
     std::string(
         "usage: facexfer evaluate [--protocol double|groundtruth|jeeliz|openings|all] [options]\n\n"
         "Runs the evaluation protocols of DESIGN §5 with ICT FaceKit as the source and prints each\n"
         "as a Markdown table on stdout (progress on stderr):\n"
         "  double       the paper's Table I: its seven expressions transferred onto each target and\n"
         "               back, Procrustes-aligned; e3D and e_disp beside the no-transfer baseline.\n"
         "               Targets: ICT FaceKit itself, every shared mesh with a landmark sidecar, the\n"
         "               remeshed far person (below). Two more rows: the way back through the inverse\n"
         "               of the way there (what the target's own surface costs), and, on the persons,\n"
         "               the true correspondence both ways.\n"
         "  groundtruth  a new ICT person far from the generic head, remeshed to ~5k and ~40k vertices\n"
         "               (face-only and uniform samplings) with every expression known at the new\n"
         "               vertices; all 57 expressions transferred and measured (mm, e_disp, lips on\n"
         "               jaw-opening shapes) beside nearest-vertex copy, no transfer and (--peer)\n"
         "               Blender's Surface Deform.\n"
         "  jeeliz       the Jeeliz boy's 11 artist morphs beside the transfer of matching ICT shapes.\n"
         "  openings     lid and lip gaps after eyeBlink_L/R and mouthClose on each target.\n\n"
         "options:\n"
         "  --protocol P          one protocol or all (default all)\n"
         "  --source DIR          ICT FaceKit folder (default DATA/ict-facekit)\n"
         "  --data DIR            the shared meshes (default $FACEXFER_DATA, else ../shared/data)\n"
         "  --landmarks-dir DIR   landmark sidecars <folder>.landmarks.json (default tests/data/landmarks)\n"
         "  --person-weights W    identity weights of the far person (default 3,-3,3,-3,-3: 12-15 mm)\n"
         "  --targets a,b         run the double transfer and openings on these targets only\n"
         "                        (ict-facekit, jeeliz-boy, mediapipe, lee-perry-smith, jeeliz-fox,\n"
         "                        person-5k-face, person-5k-uniform, person-40k-face, person-40k-uniform)\n"
         "  --peer DIR            Surface Deform outputs: DIR/<target>/surface-deform/index.json\n"
         "                        (bench/peer raw format), added to the ground-truth table\n"
         "  --export DIR          write each remeshed target, its truth and facexfer's output in the\n"
         "                        bench/peer raw format under DIR/<target>/ (to run the peer on them)\n"
         "  --json OUT.json       all results as JSON\n"
         "  --markdown OUT.md     all tables as Markdown\n"
         "  --quick               a small run (few expressions, one target) for tests\n"
         "  --smooth              smooth the transferred displacements (as `transfer --smooth`)\n"
         "  --fit-lids            fit the lids (as `transfer --fit-lids`; the default)\n"
         "  --no-fit-lids         carry the lids' motion as it is (as `transfer --no-fit-lids`)\n"
         "  --no-fill-tears       leave the mapping's tears unfilled (as `transfer --no-fill-tears`)\n"
         "  --no-rigid-parts      bend separate parts vertex by vertex (as `transfer --no-rigid-parts`)\n"
         "  --no-lids-in-front    leave lids behind eyeballs (as `transfer --no-lids-in-front`)\n"
         "mapping (as for `facexfer map`; each protocol runs with them):\n") +
         kMappingChoiceHelp + kDeviceHelp,
     {"cpu", "quick", "smooth", "fit-lids", "no-fit-lids", "no-fill-tears", "no-rigid-parts", "no-lids-in-front"},
     {"protocol", "source", "data", "landmarks-dir", "person-weights", "targets", "peer", "export", "json", "markdown",
      "device", "carry", "displacement-map", "displacement-scale"},
     run_evaluate});

}  // namespace
}  // namespace facexfer::cli
