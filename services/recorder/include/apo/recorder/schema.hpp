#pragma once

/// The `omgidl` schema of a recorded type: one self-contained OMG IDL text (MCAP registry), made
/// from the project's IDL files as they were at build time.

#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace apo::recorder {

/// One IDL file: its name ("sensor.idl") and its text.
struct IdlFile {
  std::string_view name;
  std::string_view text;
};

/// The files of idl/ built into this program.
std::span<const IdlFile> builtin_idl_files();

/// The IDL text for the scoped type `type_name` ("apo::msg::Image"): the file defining the
/// struct (or enum), preceded by the files it includes, recursively and each once, with the
/// #include lines removed. nullopt if no file defines it.
std::optional<std::string> omgidl_schema(std::string_view type_name,
                                         std::span<const IdlFile> files = builtin_idl_files());

}  // namespace apo::recorder
