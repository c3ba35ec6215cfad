# One folder per service: <name>_core (pure), <name>_node (DDS wiring), the executable.
add_subdirectory(relation_classifier)
add_subdirectory(planner)
add_subdirectory(sensor_sim)
add_subdirectory(segmenter)
add_subdirectory(recognizer)
add_subdirectory(recorder)
add_subdirectory(executor)
# The CLI last: it links the stages' offline tools (apo classify, apo plan, apo bag).
add_subdirectory(cli)
