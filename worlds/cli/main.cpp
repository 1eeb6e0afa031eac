#include "worlds/cli/cli.h"

int main(int argc, char** argv) { return raven::CliMain(argc, argv); }
