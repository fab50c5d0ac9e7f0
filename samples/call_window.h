/*
 * parke-call's window (--window): the received video on screen, through
 * SDL2 when the build found it (PARKE_HAVE_SDL2), else every call fails with
 * a reason.  One window, 4:2:0 pictures as they come; frames are shown no
 * earlier than their call time (a call on the virtual clock then plays in
 * real time); closing the window or Escape ends the call.
 */
#ifndef PARKE_CALL_WINDOW_H
#define PARKE_CALL_WINDOW_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"

typedef struct CallWindow CallWindow;

/* 1 when the window support was built in. */
int call_window_available(void);
/* Open the window for w x h pictures; err receives a one-line reason. */
int call_window_open(CallWindow **out, const char *title, int w, int h, char *err, size_t errlen);
/* Show pic once call time now_us has come on the real clock. */
int call_window_show(CallWindow *win, const ParkePicture *pic, int64_t now_us);
/* Handle window events: 1 when the user closed it. */
int call_window_closed(CallWindow *win);
/* Pictures shown so far. */
int64_t call_window_frames(const CallWindow *win);
void call_window_close(CallWindow **win);

#endif
