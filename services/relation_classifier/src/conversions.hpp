#pragma once

// The classifier's conversions are the shared library apo::relation_classifier_msg (the planner
// and the executor read the topic through it); this header keeps the local include working.

#include "apo/relation_classifier/msg_conversions.hpp"
