# The study layer: the study model, candidates (closure once, memoised), cache keys, the evaluation of
# a candidate at a fidelity, references, multi-fidelity runs; returns a StudyResult (no files).
fgs_module(study DEPS fgs_search fgs_objectives fgs_evaluate fgs_porosity fgs_geometry fgs_defect)
