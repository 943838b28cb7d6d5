#include "estimator/core/camera.h"
