#pragma once
/// FGS_CLONES: compile an element kernel for AVX-512, AVX2/FMA and a generic target, chosen at run
/// time (GCC function multi-versioning), so one binary uses the machine's widest vectors. Kernels are
/// plain fixed-size loops that the compiler vectorises.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define FGS_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define FGS_CLONES
#endif
