#pragma once

/// `apo classify FILE|-`: the relation classifier offline. Reads a world model (apo_common's
/// world-model JSON) or {"normals": [[x, y, z], ...]} and prints the relation as JSON; see
/// services/relation_classifier/README.md for the formats.

#include <iosfwd>
#include <string>
#include <vector>

namespace apo::relation_classifier {

/// argv[0] = "classify"; options --models DIR, --workcell FILE, --pre FILE, --help. Prints the
/// result on stdout and errors on stderr. Returns 0 on success, 1 on bad input (unreadable or
/// invalid file, unknown model, penetrating objects, ...), 2 on a usage error.
int classify_command(int argc, char** argv);

/// The same with explicit streams; `args` excludes argv[0].
int classify_command(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                     std::ostream& err);

}  // namespace apo::relation_classifier
