# The study layer: the study model, candidates (closure once, memoised), cache keys, the evaluation of
# a candidate at a fidelity, references, multi-fidelity runs; returns a StudyResult (no files).
fgs_module(study DEPS fgs_search fgs_objectives fgs_evaluate fgs_porosity fgs_geometry fgs_defect)

# The MPI farm (mpi_farm.cpp) is built with MPI when the library is found; without it the build works
# and `--mpi` says that this build has no MPI. FGS_HAVE_MPI (a cache variable) tells tests and benches.
option(FGS_WITH_MPI "Build the MPI farm of study evaluations when MPI is found" ON)
set(FGS_HAVE_MPI OFF CACHE INTERNAL "the study module is built with MPI")
if(FGS_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    # fgs_study is static: the executables that link it resolve MPI::MPI_CXX in their own folders.
    set_target_properties(MPI::MPI_CXX PROPERTIES IMPORTED_GLOBAL TRUE)
    target_compile_definitions(fgs_study PRIVATE FGS_HAVE_MPI)
    target_link_libraries(fgs_study PRIVATE MPI::MPI_CXX)
    set(FGS_HAVE_MPI ON CACHE INTERNAL "the study module is built with MPI")
  endif()
endif()
message(STATUS "fgscaffold MPI farm: ${FGS_HAVE_MPI}")
