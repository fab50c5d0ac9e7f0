/* Range coder: encoder/decoder agreement on every symbol including the
 * coder state, compression close to the entropy, termination, overflow,
 * trailing data, garbage input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <cmocka.h>

#include "parke/common.h"
#include "rangecoder.h"

#include "test_rng.h"

enum { KIND_BIT, KIND_BYPASS, KIND_SINT };

typedef struct Sym {
    int kind, ctx, n;
    int32_t v, cond;
} Sym;

#define NSYM 20000
#define NCTX 8

static Sym syms[NSYM];
static uint32_t states[NSYM];
static uint8_t buf[NSYM * 8];

static int32_t random_sint(void)
{
    int cls = (int)(rnd() % 32);
    int32_t mag = cls == 31 ? INT32_MAX : (int32_t)(rnd() ^ (rnd() << 16)) & ((1 << cls) - 1);
    return rnd() & 1 ? -mag : mag;
}

static void make_symbols(void)
{
    /* Each context has its own skew so that adaptation matters. */
    uint32_t skew[NCTX];
    for (int c = 0; c < NCTX; c++)
        skew[c] = rnd() % 1024;
    for (int i = 0; i < NSYM; i++) {
        Sym *s = &syms[i];
        s->kind = (int)(rnd() % 3);
        s->ctx = (int)(rnd() % NCTX);
        s->n = (int)(rnd() % 33);
        s->v = s->kind == KIND_BIT ? (rnd() % 1024 < skew[s->ctx]) :
               s->kind == KIND_BYPASS ? (int32_t)(rnd() ^ (rnd() << 16)) : random_sint();
        if (s->kind == KIND_BYPASS && s->n < 32)
            s->v &= (int32_t)((1u << s->n) - 1);
        s->cond = rnd() % 3 ? 0 : random_sint();
    }
}

static int encode_all(size_t cap)
{
    ParkeRangeEncoder e;
    ParkeRcProb p[NCTX];
    ParkeSintCtx sc[NCTX];
    parke_rc_prob_init(p, NCTX);
    for (int c = 0; c < NCTX; c++)
        parke_sint_ctx_init(&sc[c]);
    parke_rc_enc_init(&e, buf, cap);
    for (int i = 0; i < NSYM; i++) {
        const Sym *s = &syms[i];
        if (s->kind == KIND_BIT)
            parke_rc_enc_bit(&e, &p[s->ctx], s->v);
        else if (s->kind == KIND_BYPASS)
            parke_rc_enc_bypass(&e, (uint32_t)s->v, s->n);
        else
            parke_rc_enc_sint(&e, &sc[s->ctx], s->cond, s->v);
        states[i] = parke_rc_enc_state(&e);
    }
    return parke_rc_enc_finish(&e);
}

static void test_agreement_with_state(void **state)
{
    make_symbols();
    int len = encode_all(sizeof(buf));
    assert_true(len > 0);
    /* Exactly-sized copy: the decoder must not read past it. */
    uint8_t *data = malloc((size_t)len);
    assert_non_null(data);
    memcpy(data, buf, (size_t)len);
    ParkeRangeDecoder d;
    ParkeRcProb p[NCTX];
    ParkeSintCtx sc[NCTX];
    parke_rc_prob_init(p, NCTX);
    for (int c = 0; c < NCTX; c++)
        parke_sint_ctx_init(&sc[c]);
    parke_rc_dec_init(&d, data, (size_t)len);
    for (int i = 0; i < NSYM; i++) {
        const Sym *s = &syms[i];
        int32_t v;
        if (s->kind == KIND_BIT)
            v = parke_rc_dec_bit(&d, &p[s->ctx]);
        else if (s->kind == KIND_BYPASS)
            v = (int32_t)parke_rc_dec_bypass(&d, s->n);
        else
            v = parke_rc_dec_sint(&d, &sc[s->ctx], s->cond);
        assert_int_equal(v, s->v);
        assert_int_equal(parke_rc_dec_state(&d), states[i]);
    }
    assert_int_equal(parke_rc_dec_finish(&d), 0);
    free(data);
}

static void test_close_to_entropy(void **state)
{
    enum { N = 20000 };
    const double p1 = 0.05;
    ParkeRangeEncoder e;
    ParkeRcProb p = PARKE_RC_PROB_INIT;
    int ones = 0;
    parke_rc_enc_init(&e, buf, sizeof(buf));
    for (int i = 0; i < N; i++) {
        int bit = rnd() % 10000 < p1 * 10000;
        ones += bit;
        parke_rc_enc_bit(&e, &p, bit);
    }
    int len = parke_rc_enc_finish(&e);
    double f = (double)ones / N;
    double ideal = N * -(f * log2(f) + (1 - f) * log2(1 - f)) / 8;
    printf("skewed source: %d bytes, empirical entropy %.0f bytes\n", len, ideal);
    /* Adapting with shift 4 tracks fast but costs some 10-20 % here. */
    assert_true(len > 0);
    assert_true(len < ideal * 1.25 + 8);
    assert_true(len > ideal * 0.95);
}

static void test_empty_and_tiny(void **state)
{
    ParkeRangeEncoder e;
    parke_rc_enc_init(&e, buf, sizeof(buf));
    assert_int_equal(parke_rc_enc_finish(&e), 0);
    /* A few likely bits cost less than a byte each, flush included. */
    ParkeRcProb p = PARKE_RC_PROB_INIT;
    parke_rc_enc_init(&e, buf, sizeof(buf));
    for (int i = 0; i < 8; i++)
        parke_rc_enc_bit(&e, &p, 0);
    int len = parke_rc_enc_finish(&e);
    assert_true(len >= 0 && len <= 1);
    ParkeRangeDecoder d;
    p = PARKE_RC_PROB_INIT;
    parke_rc_dec_init(&d, buf, (size_t)len);
    for (int i = 0; i < 8; i++)
        assert_int_equal(parke_rc_dec_bit(&d, &p), 0);
    assert_int_equal(parke_rc_dec_finish(&d), 0);
}

static void test_probability_bounds(void **state)
{
    ParkeRangeEncoder e;
    ParkeRcProb p0 = PARKE_RC_PROB_INIT, p1 = PARKE_RC_PROB_INIT;
    parke_rc_enc_init(&e, buf, sizeof(buf));
    for (int i = 0; i < 5000; i++) {
        parke_rc_enc_bit(&e, &p0, 0);
        parke_rc_enc_bit(&e, &p1, 1);
    }
    assert_int_equal(p0, 32753);
    assert_int_equal(p1, 15);
    assert_true(parke_rc_enc_finish(&e) >= 0);
}

static void test_overflow(void **state)
{
    make_symbols();
    int full = encode_all(sizeof(buf));
    assert_true(full > 16);
    memset(buf, 0xEE, sizeof(buf));
    assert_int_equal(encode_all((size_t)full / 2), PARKE_ERR(ENOBUFS));
    assert_int_equal(buf[full / 2], 0xEE);   /* nothing past the budget */
}

static void test_uncodable(void **state)
{
    ParkeRangeEncoder e;
    ParkeSintCtx c;
    parke_sint_ctx_init(&c);
    parke_rc_enc_init(&e, buf, sizeof(buf));
    parke_rc_enc_sint(&e, &c, 0, INT32_MIN);
    assert_int_equal(parke_rc_enc_finish(&e), PARKE_ERR(EINVAL));
}

static void test_trailing_bytes_detected(void **state)
{
    ParkeRangeEncoder e;
    ParkeRcProb p = PARKE_RC_PROB_INIT;
    parke_rc_enc_init(&e, buf, sizeof(buf));
    for (int i = 0; i < 100; i++)
        parke_rc_enc_bit(&e, &p, (int)(rnd() & 1));
    int len = parke_rc_enc_finish(&e);
    assert_true(len > 0);
    memset(buf + len, 0x5A, 8);
    /* Reading the same 100 symbols from data with extra bytes behind. */
    ParkeRangeDecoder d;
    p = PARKE_RC_PROB_INIT;
    parke_rc_dec_init(&d, buf, (size_t)len + 8);
    for (int i = 0; i < 100; i++)
        parke_rc_dec_bit(&d, &p);
    assert_int_equal(parke_rc_dec_finish(&d), PARKE_ERR_DATA);
}

static void test_garbage_decodes_safely(void **state)
{
    for (int t = 0; t < 300; t++) {
        size_t n = rnd() % 64;
        uint8_t *g = malloc(n ? n : 1);
        assert_non_null(g);
        for (size_t i = 0; i < n; i++)
            g[i] = (uint8_t)rnd();
        ParkeRangeDecoder d;
        ParkeSintCtx c;
        parke_sint_ctx_init(&c);
        parke_rc_dec_init(&d, g, n);
        for (int k = 0; k < 100; k++) {
            int32_t v = parke_rc_dec_sint(&d, &c, k);
            assert_true(v != INT32_MIN);
        }
        free(g);
    }
}

int main(void)
{
    seed_rng();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_agreement_with_state),
        cmocka_unit_test(test_close_to_entropy),
        cmocka_unit_test(test_empty_and_tiny),
        cmocka_unit_test(test_probability_bounds),
        cmocka_unit_test(test_overflow),
        cmocka_unit_test(test_uncodable),
        cmocka_unit_test(test_trailing_bytes_detected),
        cmocka_unit_test(test_garbage_decodes_safely),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
