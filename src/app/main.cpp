// cbrtf executable: everything it does is library code in src/app/commands.cpp.
#include "app/commands.h"

int main(int argc, char** argv) { return cbr::runCli(argc, argv); }
