/*
 * libav* print to stderr by default; parke's library never prints, so every
 * entry point that uses libav* routes its messages to a silent callback first.
 * (A program that wants them can install its own av_log callback afterwards.)
 */
#include <pthread.h>
#include <stdarg.h>

#include <libavutil/log.h>

#include "av_quiet.h"

static void silent(void *avcl, int level, const char *fmt, va_list vl)
{
    (void)avcl;
    (void)level;
    (void)fmt;
    (void)vl;
}

static void install(void)
{
    av_log_set_callback(silent);
}

void parke_av_quiet(void)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, install);
}
