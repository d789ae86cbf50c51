// The command-line interface: parses arguments and calls design/ and library functions,
// nothing more. Each family of subcommands registers itself on the app; a subcommand's
// callback runs it. Errors become one line on stderr (`cbrtf: error: <reason> (<place>)`)
// and a non-zero exit, with the library's places turned into the CLI's options
// (cli_args.h).
#pragma once

namespace CLI {
class App;
}

namespace cbr {

int runCli(int argc, char** argv);

void addDataCommands(CLI::App& app);   // phantom, convert (data_commands.cpp)
void addKbCommands(CLI::App& app);     // kb build|add|info|check|features|index (kb_commands.cpp)
void addQueryCommands(CLI::App& app);  // retrieve, query (query_commands.cpp)
void addTfCommands(CLI::App& app);     // render, tf export|optimise (tf_commands.cpp)
void addEvalCommands(CLI::App& app);   // evaluate, evaluate-lines (eval_commands.cpp)
void addServeCommands(CLI::App& app);  // serve, demo (server.cpp)

}  // namespace cbr
