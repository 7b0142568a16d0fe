# The MPI farm: its wire format, launch detection and fingerprint (always), and `fgscaffold pareto`
# under mpirun on localhost (only when the study module has MPI and mpiexec is found).
fgs_add_test(test_mpi_farm SOURCES test_mpi_farm.cpp LIBS fgs_study fgs_io)
target_compile_definitions(test_mpi_farm PRIVATE FGS_EXE="$<TARGET_FILE:fgscaffold>")
add_dependencies(test_mpi_farm fgscaffold)

if(FGS_HAVE_MPI AND MPIEXEC_EXECUTABLE)
  # Open MPI needs leave to oversubscribe 2 cores with 3 ranks, and to run as root where CI does.
  execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE mpiexec_version
                  ERROR_QUIET)
  set(mpiexec_flags "")
  if(mpiexec_version MATCHES "Open MPI|OpenRTE")
    set(mpiexec_flags "--oversubscribe --allow-run-as-root")
  endif()
  # The farm with a synthetic handler: concurrent requests, uneven slots, a throwing handler.
  add_executable(farm_check farm_check.cpp)
  target_link_libraries(farm_check PRIVATE fgs_study fgs_options Threads::Threads)
  separate_arguments(mpiexec_flag_list UNIX_COMMAND "${mpiexec_flags}")
  add_test(NAME MpiFarm.ChecksUnderMpirun
           COMMAND ${MPIEXEC_EXECUTABLE} ${mpiexec_flag_list} -np 3 $<TARGET_FILE:farm_check>)
  set_tests_properties(MpiFarm.ChecksUnderMpirun PROPERTIES RESOURCE_LOCK mpi_ranks TIMEOUT 120)

  add_executable(test_mpi_run test_mpi_run.cpp)
  target_link_libraries(test_mpi_run PRIVATE fgs_io GTest::gtest_main fgs_options)
  target_compile_definitions(test_mpi_run PRIVATE
    FGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FGS_BINARY_DIR="${PROJECT_BINARY_DIR}"
    FGS_EXE="$<TARGET_FILE:fgscaffold>" FGS_MPIEXEC="${MPIEXEC_EXECUTABLE}"
    FGS_MPIEXEC_FLAGS="${mpiexec_flags}")
  add_dependencies(test_mpi_run fgscaffold)
  # The threaded run is the fixture the MPI runs compare with; the MPI runs share the 2 cores, so
  # they run one at a time (RESOURCE_LOCK) while ctest -j runs the rest of the suite beside them.
  add_test(NAME MpiRun.Baseline COMMAND test_mpi_run --gtest_filter=MpiRun.Baseline)
  set_tests_properties(MpiRun.Baseline PROPERTIES FIXTURES_SETUP mpi_baseline TIMEOUT 300)
  foreach(name WorkerWithAnotherStudyStopsTheJob WorkerThatCannotReadTheStudyStopsTheJob
               BadStudyOnEveryRankIsOneError)
    add_test(NAME MpiRun.${name} COMMAND test_mpi_run --gtest_filter=MpiRun.${name})
    set_tests_properties(MpiRun.${name} PROPERTIES RESOURCE_LOCK mpi_ranks TIMEOUT 120)
  endforeach()
  foreach(name ThreeRanksGiveTheThreadedRun OneRankIsTheThreadedRun KilledWorkerResumesToTheSameFront
               KilledRankZeroResumesToTheSameFront SigtermToTheJobSealsTheJournalAndTheSameCommandResumes
               SigtermToAWorkerEndsTheJobAndTheSameCommandResumes)
    add_test(NAME MpiRun.${name} COMMAND test_mpi_run --gtest_filter=MpiRun.${name})
    set_tests_properties(MpiRun.${name} PROPERTIES FIXTURES_REQUIRED mpi_baseline
                         RESOURCE_LOCK mpi_ranks TIMEOUT 300)
  endforeach()
endif()
