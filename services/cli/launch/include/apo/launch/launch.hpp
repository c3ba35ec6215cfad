#pragma once

// `apo launch`: runs the services of a launch file (see README.md beside this library).

namespace apo::launch {

/// Entry point of `apo launch FILE [--print] [--only NAME[,NAME...]]...`; argv[0] is the
/// subcommand name ("launch"). Returns the process exit code: 0 when the services ran and
/// stopped, 1 when one failed permanently or the launcher itself failed, 2 for a usage error, a
/// malformed launch file or a program that does not exist (with --print too, after printing).
int main(int argc, char** argv);

}  // namespace apo::launch
