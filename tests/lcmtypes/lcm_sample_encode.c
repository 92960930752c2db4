/* Prints the C encoding of the shared sample record as hex, for test_lcmtypes_python.py. */
#include <stdio.h>
#include <stdlib.h>

#include "sample.h"

int main(void)
{
    ufm_loop_timing_t m = ufm_test_sample_timing();
    unsigned char buf[256];
    int n = ufm_loop_timing_t_encode(buf, 0, (int)sizeof buf, &m);
    if (n < 0) {
        fprintf(stderr, "encode failed: %d\n", n);
        return EXIT_FAILURE;
    }
    for (int i = 0; i < n; ++i)
        printf("%02x", buf[i]);
    printf("\n");
    return EXIT_SUCCESS;
}
