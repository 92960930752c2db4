/* The sensor models: the encoder error never exceeds the paper's 0.006 rad (noise plus rounding
 * together) and fills that band, readings are multiples of the resolution, the same seed gives
 * the same sequence and another seed another one. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "ufm/plant/sensors.h"
#include "ufm_check.h"

static ufm_sensor_params_t params(void)
{
    ufm_sensor_params_t p = {0};
    p.encoder_noise = 0.006;
    p.encoder_resolution = 2.0 * 3.14159265358979323846 / 1048576.0;
    p.strain_noise = 5e-7;
    p.strain_resolution = 1e-9;
    p.seed = 42;
    return p;
}

START_TEST(test_encoder_error_bound)
{
    ufm_sensor_params_t p = params();
    ufm_sensor_state_t st;
    ufm_sensors_init(&p, &st);
    double emax = 0.0, sum = 0.0, worst_q = 0.0;
    enum { N = 1000000 };
    for (int i = 0; i < N; ++i) {
        const double th[2] = {3.4 + 1e-6 * i, -0.3 - 2e-6 * i};
        double out[2];
        ufm_sensors_encoders(&p, &st, th, out);
        for (int j = 0; j < 2; ++j) {
            double e = out[j] - th[j];
            emax = fmax(emax, fabs(e));
            sum += e;
            double k = out[j] / p.encoder_resolution;
            worst_q = fmax(worst_q, fabs(k - nearbyint(k)));
        }
    }
    printf("encoder: max |error| %.6f rad (bound 0.006), mean %.2e rad, off-grid %.1e quanta\n", emax,
           sum / (2.0 * N), worst_q);
    ck_assert_double_le(emax, 0.006 + 1e-15);
    ck_assert_double_ge(emax, 0.0059); /* the band is used, not a fraction of it */
    ck_assert_double_lt(fabs(sum / (2.0 * N)), 2e-5);
    ck_assert_double_lt(worst_q, 1e-6);
}
END_TEST

START_TEST(test_seeded_and_reproducible)
{
    ufm_sensor_params_t p = params();
    ufm_sensor_state_t a, b, c;
    ufm_sensors_init(&p, &a);
    ufm_sensors_init(&p, &b);
    p.seed = 43;
    ufm_sensors_init(&p, &c);
    int differ = 0;
    for (int i = 0; i < 1000; ++i) {
        double ua = ufm_sensors_uniform(&a), ub = ufm_sensors_uniform(&b), uc = ufm_sensors_uniform(&c);
        ck_assert(ua == ub);
        ck_assert(ua >= -1.0 && ua < 1.0);
        differ += ua != uc;
    }
    ck_assert_int_gt(differ, 990);
    /* The first numbers of seed 42 are fixed forever: a changed generator changes every result. */
    ufm_sensors_init(&(ufm_sensor_params_t){.seed = 42}, &a);
    double first = ufm_sensors_uniform(&a);
    printf("seed 42 first uniform: %.17g\n", first);
    ck_assert(first == -0.83227405788023567);
    ufm_sensors_init(&(ufm_sensor_params_t){.seed = 42}, &b);
    ck_assert(first == ufm_sensors_uniform(&b));
}
END_TEST

START_TEST(test_strain_bound)
{
    ufm_sensor_params_t p = params();
    ufm_sensor_state_t st;
    ufm_sensors_init(&p, &st);
    double emax = 0.0;
    for (int i = 0; i < 100000; ++i) {
        const double s[2] = {2.4e-5, -1e-6};
        double out[2];
        ufm_sensors_strain(&p, &st, s, out);
        emax = fmax(emax, fmax(fabs(out[0] - s[0]), fabs(out[1] - s[1])));
    }
    ck_assert_double_le(emax, 5e-7 + 1e-18);
    ck_assert_double_ge(emax, 4.9e-7);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("sensors");
    TCase *tc = tcase_create("sensors");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_encoder_error_bound);
    tcase_add_test(tc, test_seeded_and_reproducible);
    tcase_add_test(tc, test_strain_bound);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
