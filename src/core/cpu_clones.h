// CBRTF_CPU_CLONES: a hot function compiled twice with everything it calls inlined, for
// x86-64-v3 (AVX2, FMA), picked at load time where the CPU has it, and for the baseline
// x86-64 (SSE2). Modules whose results must not depend on the CPU build with
// -ffp-contract=off, so that the v3 clone does not fuse multiplies and adds.
#pragma once

#if defined(__x86_64__) && !defined(__clang__)
#define CBRTF_CPU_CLONES __attribute__((flatten, target_clones("arch=x86-64-v3", "default")))
#else
#define CBRTF_CPU_CLONES
#endif
