#include <dualarm/firmware/cli.hpp>

int main(int argc, char** argv) { return dualarm::firmware::run_cli(argc, argv); }
