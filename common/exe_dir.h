/*
 * The folder of the running program, so that a tool finds the programs built
 * beside it (parke-rd runs parke-enc and parke-dec, the benchmarks run
 * parke-rd and parke-dec) wherever the build tree is.
 */
#ifndef PARKE_EXE_DIR_H
#define PARKE_EXE_DIR_H

#include <stddef.h>

#include "parke/common.h"

/* dir receives the folder (no trailing slash); PARKE_ERR(ENAMETOOLONG) when
 * it does not fit in len, PARKE_ERR(ENOENT) when /proc does not tell. */
int parke_exe_dir(char *dir, size_t len);

#endif
