/*
 * The head model in memory: the generic model both ends hold, and the
 * specific model (the same mesh with the vertices moved to fit one person).
 * Everything the decoder uses is fixed point so that rendering is bit-exact.
 *
 * Coordinate frame (model space): millimetres, x to the right of the image of
 * a frontal face (the subject's left), y down, z away from the camera (into the
 * picture), so a frontal face looks towards -z.  Right-handed.  The origin is
 * the head's pivot (docs/model-format.md says where).  Triangles are wound
 * clockwise as seen from outside the head in this y-down frame (i.e. the
 * signed area in image coordinates is positive for a front-facing triangle).
 */
#ifndef PARKE_MODEL_H
#define PARKE_MODEL_H

#include <stddef.h>
#include <stdint.h>

#define PARKE_MODEL_FRAC 16            /* vertex and displacement coordinates: Q16 mm */
#define PARKE_UNIT_FRAC 12             /* unit intensities: Q12, 4096 = 1.0 */
#define PARKE_NUM_LANDMARKS 68         /* iBUG 68-point scheme */
#define PARKE_MAX_VERTICES 4096
#define PARKE_MAX_TRIANGLES 8192
#define PARKE_MAX_UNITS 64
#define PARKE_UNIT_NAME 16

/* Surface materials: what a triangle is, for fills and culling rules. */
enum ParkeMaterial {
    PARKE_MAT_SKIN = 0,     /* face, forehead, ears, neck */
    PARKE_MAT_LIP = 1,
    PARKE_MAT_EYE = 2,      /* eyeball */
    PARKE_MAT_TEETH = 3,
    PARKE_MAT_MOUTH = 4,    /* inner mouth cavity, tongue */
    PARKE_MAT_HAIR = 5,     /* top, side and back of the head */
    PARKE_MAT_COUNT
};

typedef struct ParkeVec3i {
    int32_t x, y, z;
} ParkeVec3i;

typedef struct ParkeTriangle {
    uint16_t v[3];
    uint8_t material;       /* enum ParkeMaterial */
} ParkeTriangle;

/* A landmark is a point on the mesh: w[0..2] are Q16 weights summing to 65536
 * of vertices v[0..2]; a landmark on a vertex has w = {65536, 0, 0}. */
typedef struct ParkeBinding {
    uint16_t v[3];
    int32_t w[3];
} ParkeBinding;

typedef struct ParkeDisplacement {
    uint16_t vertex;
    int32_t dx, dy, dz;     /* Q16 mm at intensity 1.0 */
} ParkeDisplacement;

enum ParkeUnitKind {
    PARKE_UNIT_AU = 0,      /* FACS action unit, animated every frame */
    PARKE_UNIT_SU = 1,      /* shape unit, fitted once per person (encoder only) */
};

/* An action unit or shape unit: a sparse displacement field. */
typedef struct ParkeUnit {
    char name[PARKE_UNIT_NAME];   /* "AU26", "AU12L", "SU_face_width", ... */
    uint8_t kind;                 /* enum ParkeUnitKind */
    int32_t min, max;             /* allowed intensity range, Q12 */
    uint32_t count;
    ParkeDisplacement *d;
} ParkeUnit;

typedef struct ParkeModel {
    char name[32];
    uint32_t version;
    uint32_t nverts;
    ParkeVec3i *verts;
    uint32_t ntris;
    ParkeTriangle *tris;
    ParkeBinding landmarks[PARKE_NUM_LANDMARKS];
    /* Closed loop of vertices on the outline of the head and neck seen from
     * the front; its projection is the ring that the rubber-sheet warp of the
     * background follows. */
    uint32_t nring;
    uint16_t *ring;
    uint32_t nunits;
    ParkeUnit *units;       /* AUs first, then SUs */
} ParkeModel;

/*
 * Parse a model from text (docs/model-format.md).  `filename` is used only in
 * the error message, which has the form "file:line: message" and is written to
 * err (errlen bytes, always terminated) on failure.  Returns 0 or a negative
 * error (PARKE_ERR_DATA for bad content, PARKE_ERR_LIMIT past the limits).
 */
int parke_model_parse(const char *text, size_t len, const char *filename,
                      ParkeModel **out, char *err, size_t errlen);
/* Read and parse a model file. */
int parke_model_load(const char *path, ParkeModel **out, char *err, size_t errlen);
/* The built-in generic model (parsed once, owned by the library; never free it). */
const ParkeModel *parke_model_builtin(void);
/* Deep copy, e.g. a generic model to be made specific. */
int parke_model_clone(const ParkeModel *m, ParkeModel **out);
void parke_model_free(ParkeModel **m);
/* Index of the unit with this name, or -1. */
int parke_model_find_unit(const ParkeModel *m, const char *name);

#endif
