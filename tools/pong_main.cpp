// `pong`: the pipeline's single executable. Each stage adds its subcommand group
// (`pong capture ...`, `pong grasp ...`); this file only wires them up and turns errors into
// one-line messages with the exit code of their kind (see datasets/core/error.h).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "datasets/core/error.h"
#include "tools/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"pong: perception-to-grasp pipeline for dexterous hands (PONG). "
               "Run `pong <command> --help` for the options of each command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "pong 0.1.0");
  pong::tools::add_all_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" with exit code 0: let CLI11 print them. Every other parse
    // error is a usage error: one line, the exit code of an InputError (2), not CLI11's own codes
    // (105, 109, ...), so scripts see one convention for bad input.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "pong: error: %s (see --help)\n", e.what());
    return pong::InputError("").exit_code();
  } catch (const pong::Error& e) {
    std::fprintf(stderr, "pong: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pong: internal error: %s\n", e.what());
    return 70;
  }
  return 0;
}
