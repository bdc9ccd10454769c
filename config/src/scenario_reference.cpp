#include "cdlab/config/scenario_reference.hpp"
