/* Bit writer and reader: round trips on random syntax, known Exp-Golomb
 * codes, sticky errors on both sides. */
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
#include "bits.h"

#include "test_rng.h"

enum { OP_U, OP_S, OP_UE, OP_SE, OP_ALIGN, OP_COUNT };

typedef struct Op {
    int kind, n;
    uint32_t v;
} Op;

static uint32_t random_value(int kind, int n)
{
    uint32_t v = rnd() ^ (rnd() << 16);
    if (kind == OP_U)
        return n == 32 ? v : v & ((1u << n) - 1);
    if (kind == OP_S) {
        int32_t lim = n == 32 ? INT32_MAX : (int32_t)((1u << (n - 1)) - 1);
        int64_t x = (int64_t)(v % ((uint64_t)lim * 2 + 2)) - lim - 1;
        return (uint32_t)(int32_t)x;
    }
    v >>= rnd() % 32;       /* small values most of the time */
    if (kind == OP_UE)
        return v == UINT32_MAX ? v - 1 : v;
    int32_t s = (int32_t)(v >> 1);
    return (uint32_t)(rnd() & 1 ? -s : s);
}

static void test_round_trip(void **state)
{
    enum { N = 4000 };
    static Op ops[N];
    static uint8_t buf[N * 8];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    for (int i = 0; i < N; i++) {
        Op *o = &ops[i];
        o->kind = (int)(rnd() % OP_COUNT);
        o->n = o->kind == OP_S ? 1 + (int)(rnd() % 32) : (int)(rnd() % 33);
        o->v = random_value(o->kind, o->n);
        switch (o->kind) {
        case OP_U: parke_bw_put_u(&bw, o->n, o->v); break;
        case OP_S: parke_bw_put_s(&bw, o->n, (int32_t)o->v); break;
        case OP_UE: parke_bw_put_ue(&bw, o->v); break;
        case OP_SE: parke_bw_put_se(&bw, (int32_t)o->v); break;
        default: parke_bw_align(&bw); break;
        }
    }
    uint64_t bits = parke_bw_bits(&bw);
    int len = parke_bw_finish(&bw);
    assert_true(len > 0);
    assert_int_equal((uint64_t)len, (bits + 7) / 8);

    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)len);
    for (int i = 0; i < N; i++) {
        const Op *o = &ops[i];
        switch (o->kind) {
        case OP_U: assert_int_equal(parke_br_get_u(&br, o->n), o->v); break;
        case OP_S: assert_int_equal(parke_br_get_s(&br, o->n), (int32_t)o->v); break;
        case OP_UE: assert_int_equal(parke_br_get_ue(&br), o->v); break;
        case OP_SE: assert_int_equal(parke_br_get_se(&br), (int32_t)o->v); break;
        default: parke_br_align(&br); break;
        }
    }
    assert_int_equal(parke_br_status(&br), 0);
    assert_true(parke_br_left(&br) < 8);
}

static void test_exp_golomb_codes(void **state)
{
    /* ue: 0 -> 1, 1 -> 010, 2 -> 011, 3 -> 00100; se: 1 -> 010, -1 -> 011 */
    uint8_t buf[4];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    parke_bw_put_ue(&bw, 0);
    parke_bw_put_ue(&bw, 1);
    parke_bw_put_ue(&bw, 2);
    parke_bw_put_ue(&bw, 3);
    parke_bw_put_se(&bw, 1);
    parke_bw_put_se(&bw, -1);
    assert_int_equal(parke_bw_bits(&bw), 1 + 3 + 3 + 5 + 3 + 3);
    assert_int_equal(parke_bw_finish(&bw), 3);
    /* 1 010 011 00100 010 011 -> 1010 0110 0100 0100 1100 0000 */
    assert_int_equal(buf[0], 0xA6);
    assert_int_equal(buf[1], 0x44);
    assert_int_equal(buf[2], 0xC0);
}

static void test_extremes(void **state)
{
    uint8_t buf[64];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    parke_bw_put_ue(&bw, UINT32_MAX - 1);
    parke_bw_put_se(&bw, INT32_MAX);
    parke_bw_put_se(&bw, -INT32_MAX);
    parke_bw_put_s(&bw, 32, INT32_MIN);
    parke_bw_put_s(&bw, 1, -1);
    int len = parke_bw_finish(&bw);
    assert_true(len > 0);
    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)len);
    assert_int_equal(parke_br_get_ue(&br), UINT32_MAX - 1);
    assert_int_equal(parke_br_get_se(&br), INT32_MAX);
    assert_int_equal(parke_br_get_se(&br), -INT32_MAX);
    assert_int_equal(parke_br_get_s(&br, 32), INT32_MIN);
    assert_int_equal(parke_br_get_s(&br, 1), -1);
    assert_int_equal(parke_br_status(&br), 0);
}

static void test_writer_rejects_unrepresentable(void **state)
{
    uint8_t buf[16];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    parke_bw_put_ue(&bw, UINT32_MAX);
    assert_int_equal(parke_bw_finish(&bw), PARKE_ERR(EINVAL));
    parke_bw_init(&bw, buf, sizeof(buf));
    parke_bw_put_se(&bw, INT32_MIN);
    assert_int_equal(parke_bw_finish(&bw), PARKE_ERR(EINVAL));
    parke_bw_init(&bw, buf, sizeof(buf));
    parke_bw_put_s(&bw, 4, 8);
    assert_int_equal(parke_bw_finish(&bw), PARKE_ERR(EINVAL));
    parke_bw_init(&bw, buf, sizeof(buf));
    parke_bw_put_u(&bw, 3, 1);
    parke_bw_put_bytes(&bw, buf, 1);    /* not aligned */
    assert_int_equal(parke_bw_finish(&bw), PARKE_ERR(EINVAL));
}

static void test_writer_budget_is_sticky(void **state)
{
    uint8_t buf[8];
    memset(buf, 0xEE, sizeof(buf));
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, 3);
    parke_bw_put_u(&bw, 16, 0x1234);
    parke_bw_put_u(&bw, 16, 0x5678);    /* one byte past the budget */
    assert_true(bw.error);
    parke_bw_init(&bw, buf, 3);
    parke_bw_put_u(&bw, 32, 0xFFFFFFFF);
    parke_bw_put_u(&bw, 1, 0);          /* fits nowhere, flag stays */
    assert_int_equal(parke_bw_bits(&bw), 33);
    assert_int_equal(parke_bw_finish(&bw), PARKE_ERR(ENOBUFS));
    assert_int_equal(buf[3], 0xEE);     /* nothing written past the budget */
    assert_int_equal(buf[4], 0xEE);
    uint8_t big[10] = { 0 };
    parke_bw_init(&bw, buf, 3);
    parke_bw_put_bytes(&bw, big, 4);
    assert_int_equal(parke_bw_finish(&bw), PARKE_ERR(ENOBUFS));
    assert_int_equal(buf[3], 0xEE);
}

static void test_reader_zeros_past_end(void **state)
{
    /* An exactly-sized heap buffer: ASan catches any read past it. */
    uint8_t *buf = malloc(2);
    assert_non_null(buf);
    buf[0] = 0xFF;
    buf[1] = 0x81;
    ParkeBitReader br;
    parke_br_init(&br, buf, 2);
    assert_int_equal(parke_br_get_u(&br, 12), 0xFF8);
    assert_int_equal(parke_br_status(&br), 0);
    assert_int_equal(parke_br_get_u(&br, 8), 0x10);  /* 0001 then four zeros */
    assert_int_equal(parke_br_status(&br), PARKE_ERR_DATA);
    assert_int_equal(parke_br_get_u(&br, 32), 0);
    assert_int_equal(parke_br_left(&br), 0);
    assert_int_equal(parke_br_status(&br), PARKE_ERR_DATA);  /* sticky */
    uint8_t out[5];
    memset(out, 0xEE, sizeof(out));
    parke_br_init(&br, buf, 2);
    parke_br_get_bytes(&br, out, 5);
    assert_int_equal(out[0], 0xFF);
    assert_int_equal(out[1], 0x81);
    assert_int_equal(out[2], 0);
    assert_int_equal(out[4], 0);
    assert_int_equal(parke_br_status(&br), PARKE_ERR_DATA);
    free(buf);
}

static void test_reader_bad_exp_golomb(void **state)
{
    uint8_t zeros[5] = { 0, 0, 0, 0, 0x80 };   /* 32 leading zeros */
    ParkeBitReader br;
    parke_br_init(&br, zeros, sizeof(zeros));
    assert_int_equal(parke_br_get_ue(&br), 0);
    assert_int_equal(parke_br_status(&br), PARKE_ERR_DATA);
    parke_br_init(&br, zeros, 2);              /* runs out first */
    assert_int_equal(parke_br_get_se(&br), 0);
    assert_int_equal(parke_br_status(&br), PARKE_ERR_DATA);
}

static void test_reader_tail(void **state)
{
    uint8_t buf[4] = { 0xA0, 1, 2, 3 };
    ParkeBitReader br;
    parke_br_init(&br, buf, sizeof(buf));
    assert_int_equal(parke_br_get_u(&br, 3), 5);
    const uint8_t *p;
    assert_int_equal(parke_br_tail(&br, &p), 3);
    assert_ptr_equal(p, buf + 1);
    parke_br_get_bytes(&br, NULL, 3);
    assert_int_equal(parke_br_tail(&br, &p), 0);
    assert_int_equal(parke_br_status(&br), 0);
}

static void test_random_garbage_reads(void **state)
{
    /* Any bytes, any read sequence: no crash, values within their widths. */
    for (int t = 0; t < 200; t++) {
        size_t n = rnd() % 24;
        uint8_t *buf = malloc(n ? n : 1);
        assert_non_null(buf);
        for (size_t i = 0; i < n; i++)
            buf[i] = (uint8_t)rnd();
        ParkeBitReader br;
        parke_br_init(&br, buf, n);
        for (int k = 0; k < 40; k++) {
            int w = 1 + (int)(rnd() % 32);
            switch (rnd() % 3) {
            case 0: assert_true(w == 32 || parke_br_get_u(&br, w) < (1u << w)); break;
            case 1: parke_br_get_ue(&br); break;
            default: parke_br_get_se(&br); break;
            }
        }
        free(buf);
    }
}

int main(void)
{
    seed_rng();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_exp_golomb_codes),
        cmocka_unit_test(test_extremes),
        cmocka_unit_test(test_writer_rejects_unrepresentable),
        cmocka_unit_test(test_writer_budget_is_sticky),
        cmocka_unit_test(test_reader_zeros_past_end),
        cmocka_unit_test(test_reader_bad_exp_golomb),
        cmocka_unit_test(test_reader_tail),
        cmocka_unit_test(test_random_garbage_reads),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
