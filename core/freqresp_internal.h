/* Internal to core/freqresp.c and its tests: the width of the batch path of core_freqresp.
 *
 * For single-input plans core_freqresp evaluates several frequencies at once, one per SIMD
 * lane, with the operations of core_freqresp_eval in the same order in every lane (the same
 * bits). The width is chosen at run time (4 where the CPU has AVX2, 2 on other x86-64, 1
 * elsewhere); tests force each width to compare them. Not part of the public interface. */
#ifndef LTI_CORE_FREQRESP_INTERNAL_H
#define LTI_CORE_FREQRESP_INTERNAL_H

/* Forces the number of frequencies core_freqresp evaluates at once in single-input plans:
 * 1 (the scalar core_freqresp_eval per frequency), 2 (SSE2), 4 (AVX2), or 0 for the automatic
 * choice. Returns CORE_OK, or CORE_EINVAL (and changes nothing) when the width is not
 * available in this build or on this CPU. Process-wide and not synchronized: for tests, set
 * while no core_freqresp runs. */
int core_freqresp_force_width(int width);

#endif
