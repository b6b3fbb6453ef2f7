#!/usr/bin/env bash
# How much two cores of this machine give over one on code that needs no memory: a
# register-only floating-point loop, run alone three times, then as two independent
# processes side by side three times. Prints the medians and the throughput ratio
# 2 t_alone / t_pair, the ceiling of any two-thread speed-up of compute-bound code here.
# Needs a C compiler (cc). Usage: scripts/core_scaling.sh [iterations, default 3e8]
set -euo pipefail
n="${1:-300000000}"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
cat > "$dir/fp.c" <<'C'
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
int main(int argc, char **argv) {
    long n = atol(argv[1]);
    double a[8] = {1, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) a[k] = a[k] * 0.9999999 + 1e-7;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double s = 0;
    for (int k = 0; k < 8; k++) s += a[k];
    printf("%.3f %g\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec), s);
    return 0;
}
C
cc -O2 -o "$dir/fp" "$dir/fp.c"
median() { sort -n | sed -n 2p; }
alone=$(for _ in 1 2 3; do "$dir/fp" "$n" | cut -d' ' -f1; done | median)
pair=$(for _ in 1 2 3; do
    "$dir/fp" "$n" > "$dir/a" & "$dir/fp" "$n" > "$dir/b"; wait
    cut -d' ' -f1 "$dir/a" "$dir/b" | sort -n | tail -1
done | median)
echo "alone ${alone} s, side by side ${pair} s (slower of the two), throughput ratio $(echo "2 * $alone / $pair" | bc -l | cut -c1-4)x"
