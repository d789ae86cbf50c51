// runCli: the subcommands, the parse, and the one error line.
#include "app/commands.h"

#include <cstdio>

#include <CLI/CLI.hpp>

#include "app/cli_args.h"
#include "core/error.h"
#include "volume/volume_io.h"

namespace cbr {

int runCli(int argc, char** argv) {
    CLI::App app{"cbrtf: transfer functions for direct volume rendering by content-based retrieval"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "cbrtf " CBRTF_VERSION);
    // Given anywhere on the line (subcommands fall through to here), before any volume is read.
    app.fallthrough();
    app.add_option_function<std::uint64_t>(
           "--max-voxels", [](std::uint64_t n) { setMaxVoxels(n); },
           "refuse volumes with more voxels than this (default " + std::to_string(kDefaultMaxVoxels) + ", 512 x 512 x 1024)")
        ->trigger_on_parse()
        ->check(CLI::PositiveNumber);
    addDataCommands(app);
    addKbCommands(app);
    addQueryCommands(app);
    addTfCommands(app);
    addEvalCommands(app);
    addServeCommands(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help, --version
        // One line, as every other error: CLI11's own report adds a second.
        std::fprintf(stderr, "cbrtf: error: %s (see --help)\n", e.what());
        return e.get_exit_code();
    } catch (const Error& e) {
        std::fprintf(stderr, "cbrtf: error: %s\n", forCli(e).what());
        return 1;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "cbrtf: error: out of memory; the input is larger than this machine can hold (--max-voxels "
                             "limits volumes)\n");
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cbrtf: error: %s\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace cbr
