// apo-bag: `apo bag` as an executable of its own.

#include "apo/bag/bag.hpp"

int main(int argc, char** argv) { return apo::bag::main(argc, argv); }
