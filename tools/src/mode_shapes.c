/* mode_shapes: link 2's two mode shapes of the model (model/include/ufm/modes.h) and the surface
 * strain per unit modal coordinate, (D/2) phi_i''(x) (what a gauge at x reads, as the plant's
 * sensor model and the controller's strain inverse take it), at N + 1 points along the link:
 * what turns the truth's q into the strain along link 2 (tools/report.py's figs. 24-25).
 *
 *   mode_shapes --config FILE [--points N]      (default N = 50)
 *
 * Prints one JSON object. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/arm_config.h"
#include "ufm/modes.h"

int main(int argc, char **argv)
{
    const char *config = NULL;
    int n = 50;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--config") == 0 && i + 1 < argc) {
            config = argv[++i];
        } else if (strcmp(argv[i], "--points") == 0 && i + 1 < argc) {
            char *end;
            const long v = strtol(argv[++i], &end, 10);
            if (*end || v < 1 || v > 10000) {
                fprintf(stderr, "mode_shapes: --points wants a whole number in 1..10000\n");
                return 2;
            }
            n = (int)v;
        } else {
            fprintf(stderr, "usage: mode_shapes --config FILE [--points N]\n");
            return 2;
        }
    }
    if (!config) {
        fprintf(stderr, "usage: mode_shapes --config FILE [--points N]\n");
        return 2;
    }
    static ufm_arm_params_t ap;
    static ufm_modes_t modes;
    char err[512];
    if (ufm_arm_params_load(config, &ap, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "mode_shapes: %s\n", err);
        return 2;
    }
    if (ufm_modes_init(&ap, &modes) != UFM_MODEL_OK) {
        fprintf(stderr, "mode_shapes: the mode shapes of %s could not be computed\n", config);
        return 1;
    }
    printf("{\n  \"l2\": %.12g,\n  \"D\": %.12g,\n  \"x\": [", modes.L, ap.D);
    for (int k = 0; k <= n; ++k)
        printf("%s%.12g", k ? ", " : "", modes.L * k / n);
    for (int what = 0; what < 2; ++what) {
        printf("],\n  \"%s\": [", what == 0 ? "phi" : "strain_per_q");
        for (int i = 0; i < 2; ++i) {
            printf("%s[", i ? ", " : "");
            for (int k = 0; k <= n; ++k) {
                double sh[3];
                ufm_mode_shape(&modes, i, modes.L * k / n, sh);
                printf("%s%.12g", k ? ", " : "", what == 0 ? sh[0] : 0.5 * ap.D * sh[2]);
            }
            printf("]");
        }
    }
    printf("]\n}\n");
    return 0;
}
