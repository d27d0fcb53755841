#include <dualarm/tools/cli.hpp>

int main(int argc, char** argv) { return dualarm::tools::run_cli(argc, argv); }
