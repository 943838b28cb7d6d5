esvio_library(NAME sim_events
  SOURCES event_generator.cpp noise_model.cpp adaptive_sampler.cpp
  DEPS VoxelESVIO::core opencv_core opencv_imgproc)
# stepWarped's exact sample bound relies on the sample and its bound rounding the same way:
# no fused multiply-add contraction in one and not the other (no effect on x86-64 without FMA).
set_source_files_properties(event_generator.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
