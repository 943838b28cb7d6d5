# esvio_convert end to end: the built binary converts the real samples of ../shared/data/events
# (skipped when absent) and hand-made bad inputs; the result is opened with the estimator's
# dataset reader (pipeline::DatasetRunner) and the io readers.
esvio_test(NAME test_convert
  SOURCES test_convert.cpp
  DEPS VoxelESVIO::pipeline VoxelESVIO::io)
if(TARGET esvio_convert)
  add_dependencies(test_convert esvio_convert)
endif()
