#pragma once

/// `apo plan`: the planner offline. Reads the pre and post world models (apo_common's world-model
/// JSON), identifies the transition with the relation classifier's task identification, plans it
/// and prints the plan as JSON (the JSON form of apo/plan/task_plan); see
/// services/planner/README.md.

#include <iosfwd>
#include <string>
#include <vector>

namespace apo::planner {

/// argv[0] = "plan"; options --post FILE (required), --pre FILE, --models DIR, --workcell FILE,
/// --config FILE, --help. Prints the plan on stdout and errors on stderr. Returns 0 for a plan,
/// 1 for a failed plan (printed too) or bad input (unreadable or invalid file, unknown model,
/// penetrating objects, ...), 2 on a usage error.
int plan_command(int argc, char** argv);

/// The same with explicit streams; `args` excludes argv[0]. A file name "-" reads `in`.
int plan_command(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                 std::ostream& err);

}  // namespace apo::planner
