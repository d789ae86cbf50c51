// The command-line interface: parses arguments and calls library functions, nothing more.
#pragma once

namespace cbr {

int runCli(int argc, char** argv);

}  // namespace cbr
