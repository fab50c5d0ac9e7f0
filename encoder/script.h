/*
 * Parameter scripts: one line per frame of pose and action-unit values
 * (docs/script-format.md).  Used by parke-render --script and by
 * parke-enc --script to animate a photograph.
 */
#ifndef PARKE_SCRIPT_H
#define PARKE_SCRIPT_H

#include <stddef.h>

#include "model.h"
#include "pose.h"

#define PARKE_SCRIPT_MAX_FRAMES 1000000

/* One frame of a script, in the units a person writes. */
typedef struct ParkeScriptFrame {
    double yaw, pitch, roll;     /* degrees, absolute head direction */
    double dx, dy;               /* pixels, head moved from its keyframe position */
    double zoom;                 /* head size relative to the keyframe, 1 = same */
    double body_dx, body_dy;     /* pixels: the body motion (docs/renderer.md §8.5) */
    double body_zoom;            /* its scale about the picture's bottom centre, 1 = none */
    double neck_dx, neck_dy;     /* pixels: the offset of the head's neck base (§8.5) */
    double knot[2 * 16];         /* pixels: body knot j's offset x, y (knotJ_dx, knotJ_dy; §8.5) */
    double shade_gain;           /* the head's shading (docs/renderer.md §8.6): gain, 1 = none */
    double shade_gx, shade_gy;   /* its change per 100 pixels right, down */
    double shade_offset;         /* luma levels */
    double au[PARKE_MAX_UNITS];  /* intensity per model unit (AUs only are used) */
    int event;                   /* 0, or a PARKE_SCRIPT_EVENT_* */
} ParkeScriptFrame;

enum {
    PARKE_SCRIPT_EVENT_NONE = 0,
    PARKE_SCRIPT_EVENT_LOST,     /* "lost": the face is gone from here on */
    PARKE_SCRIPT_EVENT_FOUND,    /* "found": it is back */
    PARKE_SCRIPT_EVENT_RESYNC,   /* "resync": send an absolute frame here */
    PARKE_SCRIPT_EVENT_KEYFRAME, /* "keyframe": a new keyframe from here (ends a loss) */
};

typedef struct ParkeScript {
    size_t nframes;
    ParkeScriptFrame *frames;
} ParkeScript;

/*
 * Parse script text.  Unspecified values carry over from the line before; the
 * first line starts from `start` (the keyframe's values).  Errors are one line
 * "file:line: message" in err.
 */
int parke_script_parse(const char *text, size_t len, const char *filename,
                       const ParkeModel *model, const ParkeScriptFrame *start,
                       ParkeScript *out, char *err, size_t errlen);
int parke_script_load(const char *path, const ParkeModel *model,
                      const ParkeScriptFrame *start, ParkeScript *out,
                      char *err, size_t errlen);
void parke_script_free(ParkeScript *s);

/* Apply one `key=value` assignment (the same syntax as a script token). */
int parke_script_assign(ParkeScriptFrame *f, const ParkeModel *model,
                        const char *token, char *err, size_t errlen);

#endif
