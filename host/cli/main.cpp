// facexfer: give any 3D face the expressions of another. Subcommands register themselves from
// host/cli/cmd_*.cpp; this file only dispatches.
#include <iostream>

#include "host/cli/cli.h"
#include "host/core/process_memory.h"

using namespace facexfer::cli;

static void print_help() {
  std::cout << "facexfer - 3D facial expression transfer (Rotger et al., ICPR 2018)\n\n"
               "usage: facexfer COMMAND [options]    (facexfer COMMAND --help for details)\n\ncommands:\n";
  for (const auto& [name, c] : commands()) {
    std::cout << "  " << name;
    for (size_t i = name.size(); i < 12; ++i) std::cout << ' ';
    std::cout << c.summary << "\n";
  }
}

int main(int argc, char** argv) {
  facexfer::tune_process_memory(argv);  // host/core/process_memory.h
  if (argc < 2) {
    print_help();
    return kExitUsage;
  }
  std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    print_help();
    return kExitOk;
  }
  if (name == "--version") {
    std::cout << "facexfer 0.1.0\n";
    return kExitOk;
  }
  auto it = commands().find(name);
  if (it == commands().end()) {
    std::cerr << "facexfer: unknown command '" << name << "' (facexfer --help lists them)\n";
    return kExitUsage;
  }
  const Command& c = it->second;
  std::vector<std::string> rest(argv + 2, argv + argc);
  for (const auto& a : rest)
    if (a == "--help" || a == "-h") {
      std::cout << c.usage << "\n";
      return kExitOk;
    }
  auto args = Args::parse(rest, c.flags, c.options);
  if (!args.ok()) return usage_error(c, args.status().message());
  try {
    return c.run(*args);
  } catch (const std::exception& e) {  // a bug or out of memory: still a message, never a crash
    std::cerr << "facexfer " << name << ": internal error: " << e.what() << "\n";
    return kExitFailure;
  }
}
