#!/usr/bin/env bash
# Whether a square root or a division of f64 costs less on two lanes (SSE2, xmm) than on
# four (AVX, ymm) on this machine: each instruction back to back on independent data, 1e8
# times per width, the time per instruction printed. The rate pass computes its pairs'
# geometry four lanes at a time across rows (src/solver/passes.rs, `block_geometry`)
# because here both widths cost the same. Needs a C compiler (cc) and an AVX CPU.
# Usage: scripts/sqrt_div_width.sh [iterations, default 1e8]
set -euo pipefail
n="${1:-100000000}"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
cat > "$dir/w.c" <<'C'
#include <immintrin.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
int main(int argc, char **argv) {
    long n = atol(argv[1]);
    double xs[1028];
    for (int i = 0; i < 1028; i++) xs[i] = 1.0 + 0.37 * i;
    for (int op = 0; op < 2; op++) {
        /* Four accumulators, so that the adds do not serialise the loop. */
        __m256d a4[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};
        __m128d a2[4] = {_mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd()};
        __m256d one4 = _mm256_set1_pd(1.0);
        __m128d one2 = _mm_set1_pd(1.0);
        double t0 = now();
        for (long i = 0; i < n; i++) {
            __m256d x = _mm256_loadu_pd(xs + ((i * 4) & 1023));
            __m256d r = op ? _mm256_div_pd(one4, x) : _mm256_sqrt_pd(x);
            a4[i & 3] = _mm256_add_pd(a4[i & 3], r);
        }
        double t1 = now();
        for (long i = 0; i < n; i++) {
            __m128d x = _mm_loadu_pd(xs + ((i * 2) & 1023));
            __m128d r = op ? _mm_div_pd(one2, x) : _mm_sqrt_pd(x);
            a2[i & 3] = _mm_add_pd(a2[i & 3], r);
        }
        double t2 = now();
        double s[4], u[2];
        _mm256_storeu_pd(s, _mm256_add_pd(_mm256_add_pd(a4[0], a4[1]), _mm256_add_pd(a4[2], a4[3])));
        _mm_storeu_pd(u, _mm_add_pd(_mm_add_pd(a2[0], a2[1]), _mm_add_pd(a2[2], a2[3])));
        printf("%s: four lanes %.2f ns, two lanes %.2f ns per instruction (checksum %g)\n",
               op ? "divpd " : "sqrtpd", 1e9 * (t1 - t0) / n, 1e9 * (t2 - t1) / n,
               s[0] + s[1] + s[2] + s[3] + u[0] + u[1]);
    }
    return 0;
}
C
cc -O2 -mavx -o "$dir/w" "$dir/w.c"
"$dir/w" "$n"
