# Front-end quality against ground truth (temporal tracking error, stereo precision, track
# lengths) for tests, benchmarks and tools/esvio_track_report. Depends on the front-end's output
# types only (one way: frontend_eval -> frontend -> core); the trajectory evaluator
# (estimator/eval) stays free of OpenCV and of the front-end.
esvio_library(NAME frontend_eval
  SOURCES track_truth.cpp
  DEPS VoxelESVIO::frontend VoxelESVIO::core opencv_core)
