# One folder per service: <name>_core (pure), <name>_node (DDS wiring), the executable.
add_subdirectory(cli)
add_subdirectory(relation_classifier)
