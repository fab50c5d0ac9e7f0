/* Inside the stream writer (stream_writer.h): stream_writer.c sets up the
 * sequence, stream_frames.c groups and codes frames. */
#ifndef PARKE_STREAM_INTERNAL_H
#define PARKE_STREAM_INTERNAL_H

#include "render.h"
#include "stream_writer.h"

struct ParkeStreamWriter {
    ParkeStreamSettings s;
    ParkePacketFn packet;
    void *opaque;
    ParkeStreamStats stats;
    uint16_t seq;
    int failed;                     /* sticky error */

    /* the sequence, and the writer's model of the receiver */
    ParkeSequenceHeader sh;
    int nau_model;                  /* AUs of the model (length of au arrays) */
    ParkeModel *specific;           /* generic + quantised residuals: the decoder's */
    ParkePicture keyframe;          /* as the decoder decodes it */
    uint8_t keyframe_md5[16];
    ParkeFrameCoder fc;
    ParkeRenderer *renderer;
    ParkePicture recon;
    ParkeQuantParams shown;         /* last frame the receiver shows */
    uint32_t rc_state;

    /* the group being collected */
    ParkeMsgFrames group;
    uint32_t group_start;           /* frame number of its first frame */
    uint32_t next_frame;            /* frame number of the next input frame */
    uint32_t last_absolute;         /* frame number of the last absolute frame */
    int need_absolute;
    uint32_t last_setup;            /* frame number of the last setup repetition */
    uint8_t *setup_msg[3];          /* header, model, texture messages in force, kept to repeat */
    size_t setup_size[3];
    uint8_t *patch_msg;             /* the texture patch in force, kept to repeat */
    size_t patch_size;
    int face_absent;
};

/* Send one message as packets (fragmented when large). */
int parke_stream_send(ParkeStreamWriter *w, uint8_t type, uint32_t timestamp,
                      const uint8_t *msg, size_t size, uint64_t *counter);
/* Flush the group being collected. */
int parke_stream_flush(ParkeStreamWriter *w);
/* Send face_found when the face is absent (the next group is absolute). */
int parke_stream_end_absence(ParkeStreamWriter *w);
/* stream_patch.c: resend the patch in force after a repeated setup (which
 * drops it at the receiver); forget it when the keyframe changes. */
int parke_stream_repeat_patch(ParkeStreamWriter *w);
void parke_stream_drop_patch(ParkeStreamWriter *w);
/* The receiver's state hash now, showing `shown` after rc_state. */
uint64_t parke_stream_hash(const ParkeStreamWriter *w);

#endif
