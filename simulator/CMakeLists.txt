# The simulator links only estimator/core-level types and the dataset format (estimator/io),
# never the estimator's filter.
esvio_add_subdirectories(simulator)
