# Trajectory evaluation: evo-compatible timestamp association, Umeyama / position+yaw alignment,
# ATE (evo_ape statistics) and ov_eval-style RPE over travelled-distance segments.
#
# esvio_library(NAME eval) would create the target `esvio_eval`, which is the name of the
# command-line tool (tools/esvio_eval). The library target is therefore esvio_eval_lib; it is
# still used and exported as VoxelESVIO::eval.
esvio_library(NAME eval_lib
  SOURCES statistics.cpp association.cpp alignment.cpp ate.cpp rpe.cpp evaluator.cpp
          event_statistics.cpp
  DEPS VoxelESVIO::core)
set_target_properties(esvio_eval_lib PROPERTIES EXPORT_NAME eval)
add_library(VoxelESVIO::eval ALIAS esvio_eval_lib)
