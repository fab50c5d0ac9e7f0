/* parke-call's window (call_window.h). */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "call_window.h"

#ifdef PARKE_HAVE_SDL2
#include <SDL.h>

struct CallWindow {
    SDL_Window *win;
    SDL_Renderer *ren;
    SDL_Texture *tex;
    int w, h;
    int closed;
    int64_t frames;
    int64_t start_us;           /* real time of call time 0, -1 before the first frame */
    int64_t start_call_us;
};

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int call_window_available(void)
{
    return 1;
}

int call_window_open(CallWindow **out, const char *title, int w, int h, char *err, size_t errlen)
{
    *out = NULL;
    if (SDL_Init(SDL_INIT_VIDEO) != 0) {
        snprintf(err, errlen, "no window: %s", SDL_GetError());
        return PARKE_ERR(EIO);
    }
    CallWindow *cw = calloc(1, sizeof(*cw));
    if (!cw) {
        SDL_Quit();
        return PARKE_ERR(ENOMEM);
    }
    cw->w = w;
    cw->h = h;
    cw->start_us = -1;
    cw->win = SDL_CreateWindow(title, SDL_WINDOWPOS_UNDEFINED, SDL_WINDOWPOS_UNDEFINED, w, h,
                               SDL_WINDOW_RESIZABLE);
    if (cw->win)
        cw->ren = SDL_CreateRenderer(cw->win, -1, 0);
    if (cw->ren)
        cw->tex = SDL_CreateTexture(cw->ren, SDL_PIXELFORMAT_IYUV, SDL_TEXTUREACCESS_STREAMING, w, h);
    if (!cw->tex) {
        snprintf(err, errlen, "no window: %s", SDL_GetError());
        call_window_close(&cw);
        return PARKE_ERR(EIO);
    }
    *out = cw;
    return 0;
}

int call_window_show(CallWindow *cw, const ParkePicture *pic, int64_t now_us)
{
    if (pic->w != cw->w || pic->h != cw->h)
        return PARKE_ERR(EINVAL);
    /* the virtual clock runs ahead of the real one: wait for the frame's time */
    if (cw->start_us < 0) {
        cw->start_us = mono_us();
        cw->start_call_us = now_us;
    }
    for (int64_t ahead; !cw->closed &&
         (ahead = now_us - cw->start_call_us - (mono_us() - cw->start_us)) > 0;) {
        SDL_Delay((Uint32)(ahead > 20000 ? 20 : (ahead + 999) / 1000));
        call_window_closed(cw);
    }
    if (SDL_UpdateYUVTexture(cw->tex, NULL, pic->data[0], pic->stride[0], pic->data[1],
                             pic->stride[1], pic->data[2], pic->stride[2]) != 0 ||
        SDL_RenderClear(cw->ren) != 0 || SDL_RenderCopy(cw->ren, cw->tex, NULL, NULL) != 0)
        return PARKE_ERR(EIO);
    SDL_RenderPresent(cw->ren);
    cw->frames++;
    return 0;
}

int call_window_closed(CallWindow *cw)
{
    SDL_Event e;
    while (SDL_PollEvent(&e))
        if (e.type == SDL_QUIT || (e.type == SDL_KEYDOWN && e.key.keysym.sym == SDLK_ESCAPE))
            cw->closed = 1;
    return cw->closed;
}

int64_t call_window_frames(const CallWindow *cw)
{
    return cw ? cw->frames : 0;
}

void call_window_close(CallWindow **pcw)
{
    CallWindow *cw = *pcw;
    if (!cw)
        return;
    if (cw->tex)
        SDL_DestroyTexture(cw->tex);
    if (cw->ren)
        SDL_DestroyRenderer(cw->ren);
    if (cw->win)
        SDL_DestroyWindow(cw->win);
    SDL_Quit();
    free(cw);
    *pcw = NULL;
}

#else /* no SDL2 */

int call_window_available(void)
{
    return 0;
}

int call_window_open(CallWindow **out, const char *title, int w, int h, char *err, size_t errlen)
{
    (void)title;
    (void)w;
    (void)h;
    *out = NULL;
    snprintf(err, errlen, "--window: this parke-call was built without SDL2 (install libsdl2-dev "
             "and rebuild; cmake -DPARKE_WINDOW=ON)");
    return PARKE_ERR_UNSUPPORTED;
}

int call_window_show(CallWindow *win, const ParkePicture *pic, int64_t now_us)
{
    (void)win;
    (void)pic;
    (void)now_us;
    return PARKE_ERR_UNSUPPORTED;
}

int call_window_closed(CallWindow *win)
{
    (void)win;
    return 1;
}

int64_t call_window_frames(const CallWindow *win)
{
    (void)win;
    return 0;
}

void call_window_close(CallWindow **win)
{
    *win = NULL;
}

#endif
