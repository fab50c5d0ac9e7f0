/* libav* print to stderr by default; parke's library never prints. */
#ifndef PARKE_AV_QUIET_H
#define PARKE_AV_QUIET_H

/* Route libav* log messages to a silent callback (once per process). */
void parke_av_quiet(void);

#endif
