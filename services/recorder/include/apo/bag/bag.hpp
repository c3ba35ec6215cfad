#pragma once

/// `apo bag`: record the pipeline's DDS traffic to MCAP files and replay it.
///
///     apo bag record [-o FILE] [TOPIC ... | --all] [--compression zstd|lz4|none] ...
///     apo bag play FILE [--rate R] [--start-offset S] [--loop] [--topics T ...] [--remap A:=B]
///     apo bag info FILE [--json]
///     apo bag reindex FILE
///     apo bag check FILE
///     apo bag cat FILE [--topics T ...] [--full] [--count N]
///
/// services/recorder/README.md documents every option.

namespace apo::bag {

/// The `apo bag` subcommand; argv[0] is "bag". Returns the exit code: 0 success, 1 failure
/// (including a damaged file), 2 usage error.
int main(int argc, char** argv);

}  // namespace apo::bag
