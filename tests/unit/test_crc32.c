/* CRC-32 against published check values and a bitwise reference. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <cmocka.h>

#include "crc32.h"

static uint32_t reference(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++)
            c = (c >> 1) ^ (c & 1 ? 0xEDB88320u : 0);
    }
    return ~c;
}

static void test_known_vectors(void **state)
{
    assert_int_equal(parke_crc32(0, "123456789", 9), 0xCBF43926u);
    assert_int_equal(parke_crc32(0, "", 0), 0);
    assert_int_equal(parke_crc32(0, "a", 1), 0xE8B7BE43u);
    const char *fox = "The quick brown fox jumps over the lazy dog";
    assert_int_equal(parke_crc32(0, fox, strlen(fox)), 0x414FA339u);
}

static void test_incremental_and_reference(void **state)
{
    const char *s = getenv("PARKE_SEED");
    unsigned seed = s ? (unsigned)strtoul(s, NULL, 0) : (unsigned)time(NULL);
    printf("PARKE_SEED=%u\n", seed);
    srand(seed);
    uint8_t buf[3000];
    for (size_t i = 0; i < sizeof(buf); i++)
        buf[i] = (uint8_t)rand();
    for (int t = 0; t < 50; t++) {
        size_t n = (size_t)rand() % sizeof(buf), cut = n ? (size_t)rand() % n : 0;
        uint32_t whole = parke_crc32(0, buf, n);
        assert_int_equal(whole, reference(buf, n));
        assert_int_equal(parke_crc32(parke_crc32(0, buf, cut), buf + cut, n - cut), whole);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known_vectors),
        cmocka_unit_test(test_incremental_and_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
