# One library per module folder.
esvio_add_subdirectories(estimator)
