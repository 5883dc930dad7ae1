// The CLI's small shared pieces: a command registry (each subcommand lives in its own
// cmd_<name>.cpp and registers itself) and an argument parser with per-command --help.
// Only the CLI turns library Status values into messages and exit codes.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <initializer_list>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "host/core/context.h"
#include "host/core/status.h"
#include "host/mapping/build_mapping.h"

namespace facexfer::render {
struct ImageRGBA8;
}  // namespace facexfer::render

namespace facexfer::cli {

// Exit codes: 0 ok, 1 the work failed (bad input file, no device...), 2 bad usage.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// Seconds since t0 on the steady clock: the time a command reports for its steps.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Parsed command line of one subcommand. Options are `--name value` or `--name=value`; flags are
// `--name`; `-o` is an alias of `--output`. Everything else is positional.
class Args {
 public:
  // `flags`: option names that take no value. Unknown options are an error (listed in `error`).
  static Result<Args> parse(const std::vector<std::string>& argv, const std::set<std::string>& flags,
                            const std::set<std::string>& options);

  bool flag(const std::string& name) const { return flags_.count(name) > 0; }
  std::optional<std::string> get(const std::string& name) const;
  std::string get_or(const std::string& name, const std::string& fallback) const;
  // All values of an option given several times, in order.
  std::vector<std::string> get_all(const std::string& name) const;
  Result<double> get_double(const std::string& name, double fallback) const;
  Result<long> get_int(const std::string& name, long fallback) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::set<std::string> flags_;
  std::multimap<std::string, std::string> options_;
  std::vector<std::string> positional_;
};

struct Command {
  std::string name;
  std::string summary;  // one line for `facexfer --help`
  std::string usage;    // full text for `facexfer NAME --help`
  std::set<std::string> flags;
  std::set<std::string> options;
  std::function<int(const Args&)> run;
};

// Registers a command at static-initialisation time (the CLI sources are linked into the
// executable directly, so registration objects are never dropped).
struct Register {
  explicit Register(Command c);
};
const std::map<std::string, Command>& commands();

// The standard device choice of every GPU command: `--device X` (index or part of the name, see
// vk::choose_device) and `--cpu` (run the CPU reference instead). Add "cpu" to a command's flags
// and "device" to its options, append kDeviceHelp to its usage, then call open_device: a null
// context means "use the CPU reference". Without --device, a default device that is a CPU driver
// (no GPU on the machine) also gives the CPU reference. Prints the device used on stderr.
inline const char* kDeviceHelp =
    "  --device X   Vulkan device: index or part of its name (default: a GPU; with none, the CPU\n"
    "               reference, faster than a CPU Vulkan driver such as lavapipe on the same cores)\n"
    "  --cpu        run the CPU reference instead of the GPU kernels\n";
Result<std::unique_ptr<vk::Context>> open_device(const Args& args);

// The value of a direction option such as --front / --up: "X,Y,Z", finite and non-zero.
// `what` is the option's name for the message.
Result<Eigen::Vector3f> parse_vec3(const std::string& text, const std::string& what);

// "a, b c,d" -> {"a", "b c", "d"}: comma-separated names, each trimmed of surrounding spaces
// (names such as a glTF mesh's may hold inner ones); empty items dropped.
std::vector<std::string> split_names(const std::string& text);

// --carry thin-plate|thin-plate-direct|super-triangles, --displacement-map similarity|affine and
// --displacement-scale auto|size|FACTOR (host/mapping/build_mapping.h); the message names the
// bad option.
struct MappingChoice {
  mapping::Carry carry = mapping::Carry::kThinPlate;
  bool affine = false;
  double scale = 0;  // mapping::kScaleAuto (0), kScaleBySize (-1) or a factor > 0
};
Result<MappingChoice> parse_mapping_choice(const Args& args);
inline const char* kMappingChoiceHelp =
    "  --carry C                  how target points reach the source before the closest point:\n"
    "                             thin-plate (default: the landmarks' thin-plate splines through\n"
    "                             their midway shape, so that B -> A is the inverse of A -> B),\n"
    "                             thin-plate-direct (one spline, target landmarks onto the source's)\n"
    "                             or super-triangles (the paper's per-triangle affine maps)\n"
    "  --displacement-map M       how a source displacement becomes the target's: similarity (default:\n"
    "                             one rotation for the face, from the eye corners and the nose\n"
    "                             bridge) or affine (the paper's per-super-triangle maps)\n"
    "  --displacement-scale S     auto (default: keep lengths when the faces are within 2x in size,\n"
    "                             else scale by the size ratio, taken as a change of units), size\n"
    "                             (always scale by the size ratio) or a factor\n";


// The outputs a command will write, checked before it works (io::check_can_write: a mistyped
// folder fails at once, not after minutes of work, and no other output is written first). `files`
// and `folders` are option names ("output" is -o); options not given are skipped. Errors name the
// option.
Status check_outputs(const Args& args, std::initializer_list<const char*> files,
                     std::initializer_list<const char*> folders = {});

// The mesh's materials in one line for a summary ("2 materials (skin, eyes), 3 textures"), or ""
// for a mesh without.
std::string describe_materials(const Mesh& mesh);
// A face to map from or onto must have triangles: an OBJ of points alone would otherwise fail
// later, in the landmark search, with a message about rendering. Error names `what` (the option
// and file) and says what the file holds.
Status require_triangles(const Mesh& mesh, const std::string& what);

// --texture IMG: the PNG/JPEG that becomes `mesh`'s base colour (io::attach_base_color_texture),
// named by its file. Errors name the option and the file. Without the option: nothing.
Status apply_texture_option(const Args& args, Mesh& mesh, const std::string& what);
// The texture a command that renders `mesh` (render, landmarks) lays over it: its --texture IMG
// (PNG, JPEG, BMP or TGA), else the colour map all the mesh's materials show
// (io::shared_base_color_image), decoded, with a line on stderr ("COMMAND: textured with the
// mesh's skin.png"), and a note when they show several; nullopt when there is none.
Result<std::optional<render::ImageRGBA8>> render_texture(const Args& args, const Mesh& mesh, const std::string& command);
inline const char* kTextureHelp =
    "  --texture IMG              a PNG or JPEG colour map for a target without materials (a scan's\n"
    "                             Map-COL.jpg, a rig's diffuse map): the output carries it as the\n"
    "                             base colour of one material; the mesh needs UVs\n";

// Prints "facexfer NAME: message" on stderr and returns kExitFailure.
int fail(const std::string& command, const Status& status);
// Prints a usage error and the command's usage; returns kExitUsage.
int usage_error(const Command& command, const std::string& message);

}  // namespace facexfer::cli
