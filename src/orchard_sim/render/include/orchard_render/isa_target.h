// Included last by each file that is built once per instruction set (dispatch.h): from here on,
// the file's functions are compiled for ORR_ISA. Inline and template code of the headers
// included before stays baseline, so what the builds share is safe on every CPU.
// No include guard: each such file includes it once, after all others.
#if defined(ORR_ISA_AVX2)
#pragma GCC target("avx2")
#endif
