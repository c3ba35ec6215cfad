// Standalone `apo-launch FILE ...`, the same as `apo launch FILE ...`.
#include "apo/launch/launch.hpp"

int main(int argc, char** argv) { return apo::launch::main(argc, argv); }
