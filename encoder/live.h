/*
 * The analysis half of the live encoder: from a clip or a camera stream to
 * what the stream writer codes (encoder/stream_writer.h).
 *
 *   parke_live_default_settings(&s);
 *   parke_live_open(&lv, "clip.mp4", NULL, &s, err, sizeof(err));
 *   while (parke_live_next(lv, &f, err, sizeof(err)) == 0) {
 *       if (f.flags & PARKE_LIVE_KEYFRAME) k = parke_live_keyframe(lv);   new keyframe
 *       if (f.flags & PARKE_LIVE_FACE) ... f.pose, f.au ...
 *       else ... no face (PARKE_LIVE_LOST on the first such frame) ...
 *   }
 *   parke_live_close(&lv);
 *
 * Per frame: the face tracker (cascade + 68 landmarks + one-euro filter,
 * face_tracker.h), the landmark fit of the keyframe's specific model
 * (track_params.h), analysis by synthesis with the decoder's renderer
 * (refine_abs.h), the body motion (body_motion.h).  Keyframe (keyframe_select.h): the frames from the first
 * face on are held back while the selector looks at up to `key.window` of
 * them; the best one is fitted (photo_fit.h) and the held frames are then
 * analysed against it, so the output starts with a keyframe and lags the
 * input by at most the window.  Frames before the first face come out at
 * once, without a keyframe (parke_live_keyframe() is NULL).
 *
 * A new keyframe is chosen the same way when a face returns after a loss and
 * fails the identity check (another person), at a cut — the whole picture
 * jumps by more than `cut_diff` from one face frame to the next — that brings
 * another person (the identity check again), or when the background differs
 * from the keyframe's for `scene_frames` frames in a row (a scene change or
 * a camera pan: the decoder's background is the keyframe).
 */
#ifndef PARKE_LIVE_H
#define PARKE_LIVE_H

#include <stddef.h>
#include <stdint.h>

#include "face_tracker.h"
#include "fit.h"
#include "keyframe_select.h"
#include "media.h"
#include "parke/common.h"
#include "pose.h"
#include "refine_abs.h"
#include "render.h"
#include "track_params.h"

typedef struct ParkeLive ParkeLive;

typedef struct ParkeLiveSettings {
    const char *cascade_path;    /* NULL: the Debian LBP cascade (face_models.h) */
    const char *landmarks_path;  /* NULL: the Debian dlib model */
    int haar;                    /* 1: the Haar cascade from the start; default 0 (LBP) */
    int haar_fallback;           /* with the default LBP cascade: when it has found no face
                                  * in this many frames, switch to the Debian Haar cascade
                                  * (LBP misses small soft faces such as akiyo's); 0 = never;
                                  * default 25 */
    const ParkeModel *generic;   /* NULL: parke_model_builtin() */
    int32_t focal_q16;           /* the stream's camera focal length (Q16 px); 0 (default)
                                  * orthographic. Fits, refiner and eye renders use it, so the
                                  * analysis sees the camera the decoder draws with */
    ParkeFaceTrackerSettings tracker;  /* defaults; rate set from the input */
    ParkeKeyframeSettings key;
    ParkeTrackSettings track;    /* defaults; rate set from the input */
    ParkeRefineSettings refine;
    int refine_every;            /* refine every n-th face frame (the frames between keep
                                  * the last refinement's pose correction), 0 = never;
                                  * default 1 */
    double refine_region;        /* the face region compared: the landmark outline scaled
                                  * about its centre by this (refine_abs.h); default 1.15:
                                  * the jaw line inside (it pins position and scale; on
                                  * grid_bbaf2n and lrwp9a 0.9 gained 0.9-1.0 dB less face-box
                                  * PSNR, 1.25 at most 0.05 dB more) */
    int refine_mouth;            /* 0 (default): the mouth opening is left out of the
                                  * photometric error (refine_abs.h says why) */
    int eye_choice;              /* 1 (default): per eye, AU45 of the EAR or of the fit
                                  * (track_params.h), whichever renders closer to the
                                  * frame around the eye (live_eyes.c); 0: the EAR's */
    int body;                    /* 1 (default): a body motion per face frame against the
                                  * keyframe (body_motion.h), ParkeLiveFrame.body; 0: none
                                  * (body is 0) */
    int shade;                   /* 1 (default): the head's shading per face frame
                                  * (shade_fit.h, docs/live-encoder.md "Shading"),
                                  * ParkeLiveFrame.shade; 0: none (shade is 0) */
    int neck;                    /* 1 (default, with body): the neck base's offset per face
                                  * frame (neck_motion.h), ParkeLiveFrame.neck; 0: none */
    int neck_every;              /* the offset's search runs on every neck_every-th face
                                  * frame (default 10) */
    int knots;                   /* with body: this many body knots per face frame
                                  * (knot_motion.h), ParkeLiveFrame.knot; default 5; 0:
                                  * none */
    int knot_every;              /* their search runs on the frames the encoder codes
                                  * (parke_live_refine_next), at least knot_every face
                                  * frames apart (default 1); without refine_next on
                                  * every 5th face frame */
    double eye_stay;             /* the eye choice keeps the candidate nearer the last
                                  * frame's lids unless the other's error is lower by this
                                  * fraction; default 0.1 (akiyo's flickering lids) */
    int fit_lids;                /* 1 (default): the specific model's lids fitted so that
                                  * AU45 = 1 shuts the person's eye (live_internal.h
                                  * parke_live_fit_lid); 0: the generic model's gap */
    double cranium;              /* share of the head's outline above the brows in the
                                  * keyframe, against the model's, that the specific model's
                                  * cranium is scaled to (fit.h parke_fit_outline_ratio,
                                  * docs/fitting.md); 0 = the generic cranium; default 0.75 */
    int camera;                  /* 1: the path is a camera device (media.h
                                  * parke_media_open_camera), default 0 */
    int camera_w, camera_h;      /* its wanted size, 0 = 640x480 */
    int identity_check;          /* 1 (default): check a returning face */
    double scene_diff;           /* mean |grey difference| of the background thumbnail
                                  * that counts as another scene; default 28 */
    int scene_frames;            /* frames in a row; 0 = no scene check; default 5 */
    double cut_diff;             /* mean |grey difference| of the whole thumbnail from one
                                  * face frame to the next that counts as a cut, after which
                                  * the identity check runs (another person without a face
                                  * loss between); 0 = none; default 12 */
} ParkeLiveSettings;

enum {
    PARKE_LIVE_FACE = 1,         /* a face: pose and au are valid */
    PARKE_LIVE_LOST = 2,         /* first frame without the face after it was seen */
    PARKE_LIVE_FOUND = 4,        /* first frame with the face after a loss */
    PARKE_LIVE_KEYFRAME = 8,     /* a new keyframe is in force from this frame on */
};

/* Why a keyframe was chosen (ParkeLiveKeyframe.reason). */
enum {
    PARKE_LIVE_KEY_START = 0,
    PARKE_LIVE_KEY_IDENTITY = 1,
    PARKE_LIVE_KEY_SCENE = 2,
};

typedef struct ParkeLiveFrame {
    int64_t index;               /* input frame number from 0 */
    unsigned flags;              /* PARKE_LIVE_* */
    const ParkePicture *pic;     /* the input frame; valid until the next call */
    ParkePose pose;              /* final (refined) parameters */
    int32_t au[PARKE_MAX_UNITS]; /* Q12 by model unit, nau entries */
    int nau;
    ParkePose pose_lm;           /* the landmark fit alone, before refinement */
    int32_t au_lm[PARKE_MAX_UNITS];
    int refined;                 /* refinement ran on this frame */
    ParkeRefineStats refine;
    int32_t body[3];             /* the body motion (body_motion.h), 0 without a face */
    int32_t shade[4];            /* the head's shading, parke_renderer_set_shade's units,
                                  * smoothed over time; 0 without a face */
    int32_t neck[2];             /* the neck base's offset (neck_motion.h), Q16 px */
    int32_t knot[2 * PARKE_MAX_KNOTS];  /* the body knots' offsets (knot_motion.h), Q16 px */
    float lm[PARKE_NUM_LANDMARKS][2];  /* the tracked (filtered) landmarks */
    double fit_rms_px;           /* landmark fit error */
    double t_track, t_fit, t_refine, t_body, t_shade;   /* CPU seconds of each stage (t_body:
                                                         * the body motion and the neck offset) */
} ParkeLiveFrame;

typedef struct ParkeLiveKeyframe {
    int64_t index;               /* the input frame it was taken from */
    int reason;                  /* PARKE_LIVE_KEY_* */
    const ParkeModel *generic;
    const ParkeModel *specific;  /* owned by the ParkeLive, valid until the next keyframe */
    const ParkePicture *pic;     /* the whole frame */
    ParkePose pose;
    const int32_t *au;           /* Q12, nau entries */
    int nau;
    int eye_unit[2];             /* AU45L, AU45R in specific's units, -1: none */
    double eye_gap[2];           /* their keyframe opening in generic gaps (fit_lids), 0 none */
    ParkeKeyframeScore score;
    ParkeFitResult fit;          /* the generic fit (with its SUs) */
} ParkeLiveKeyframe;

void parke_live_default_settings(ParkeLiveSettings *s);

/* Open an input as parke_media_open (path, "-" for y4m on stdin, rate
 * override or NULL) and load the face data.  A one-line reason goes to err. */
int parke_live_open(ParkeLive **out, const char *path, const char *rate,
                    const ParkeLiveSettings *s, char *err, size_t errlen);
const ParkeMediaInfo *parke_live_info(const ParkeLive *lv);
/* The next analysed frame: 0, PARKE_ERR_EOF after the last, or an error. */
int parke_live_next(ParkeLive *lv, ParkeLiveFrame *f, char *err, size_t errlen);
/* Whether the frame the next parke_live_next returns is worth the analysis
 * by synthesis (1, the default: as refine_every says).  An encoder that
 * will not code that frame (the decoder interpolates it) passes 0 and saves
 * the renders: the frame keeps the last refined frame's pose correction. */
void parke_live_refine_next(ParkeLive *lv, int refine);
/* The keyframe in force, or NULL before the first face. */
const ParkeLiveKeyframe *parke_live_keyframe(const ParkeLive *lv);
/* Input frames read so far (ahead of the frames returned while a keyframe
 * window holds them back): a real-time caller's clock for when a frame was
 * first available. */
int64_t parke_live_frames_read(const ParkeLive *lv);
void parke_live_close(ParkeLive **lv);

#endif
