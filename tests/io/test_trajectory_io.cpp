#include "estimator/io/trajectory_io.h"
