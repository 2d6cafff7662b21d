/*
 * A test double of the Azure Kinect Sensor SDK (k4a 1.4) and Body Tracking SDK (k4abt 1.0 or
 * 1.1): the functions the bridge's k4abt source calls, with the headers' types and numbers,
 * playing one person in a T-pose 2.5 m in front of a level sensor at 30 frames a second.
 *
 * Built by the integration tests (tests/integration/k4abt.rs) with the cc crate, twice per
 * layout: -DDOUBLE_K4A makes libk4a.so.1.4, -DDOUBLE_K4ABT makes libk4abt.so.1.x with
 * -DK4ABT_LAYOUT=10 or 11 (the tracker configuration passed by value changed size between
 * them). -DCONTROL_PATH names a file: "absent" in it unplugs the sensor (no device, captures
 * fail), anything else plugs it back in.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define K4A_RESULT_SUCCEEDED 0
#define K4A_RESULT_FAILED 1
#define K4A_WAIT_RESULT_SUCCEEDED 0
#define K4A_WAIT_RESULT_FAILED 1
#define K4A_WAIT_RESULT_TIMEOUT 2
#define CALIBRATION_MAGIC 0x4B344143u /* written by k4a, checked by k4abt */
#define CAPTURE_MAGIC 0x43415054u

typedef struct {
    int color_format, color_resolution, depth_mode, camera_fps;
    bool synchronized_images_only;
    int32_t depth_delay_off_color_usec;
    int wired_sync_mode;
    uint32_t subordinate_delay_off_master_usec;
    bool disable_streaming_indicator;
} k4a_device_configuration_t;

typedef struct { _Alignas(4) unsigned char bytes[1032]; } k4a_calibration_t;

typedef struct { uint32_t magic; uint64_t timestamp_usec; } capture_t;

typedef struct { float x, y, z; } float3_t;
typedef struct { float w, x, y, z; } quaternion_t;
typedef struct { float3_t position; quaternion_t orientation; int confidence_level; } k4abt_joint_t;
typedef struct { k4abt_joint_t joints[32]; } k4abt_skeleton_t;

_Static_assert(sizeof(k4a_device_configuration_t) == 36, "k4a_device_configuration_t");
_Static_assert(sizeof(k4a_calibration_t) == 1032, "k4a_calibration_t");
_Static_assert(sizeof(k4abt_joint_t) == 32, "k4abt_joint_t");
_Static_assert(sizeof(k4abt_skeleton_t) == 1024, "k4abt_skeleton_t");

#define EXPORT __attribute__((visibility("default")))

__attribute__((unused)) static bool plugged_in(void) {
#ifdef CONTROL_PATH
    FILE *file = fopen(CONTROL_PATH, "r");
    if (!file) return true;
    char text[16] = {0};
    size_t n = fread(text, 1, sizeof text - 1, file);
    fclose(file);
    return !(n >= 6 && strncmp(text, "absent", 6) == 0);
#else
    return true;
#endif
}

__attribute__((unused)) static uint64_t now_usec(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (uint64_t)t.tv_sec * 1000000u + (uint64_t)t.tv_nsec / 1000u;
}

__attribute__((unused)) static void sleep_usec(uint64_t usec) {
    struct timespec t = {(time_t)(usec / 1000000u), (long)(usec % 1000000u) * 1000};
    nanosleep(&t, NULL);
}

#ifdef DOUBLE_K4A

typedef struct { bool started; uint64_t next_frame_usec; uint64_t start_usec; } device_t;

EXPORT uint32_t k4a_device_get_installed_count(void) { return plugged_in() ? 1 : 0; }

EXPORT int k4a_device_open(uint32_t index, device_t **device) {
    if (index != 0 || !plugged_in() || !device) return K4A_RESULT_FAILED;
    *device = calloc(1, sizeof(device_t));
    return *device ? K4A_RESULT_SUCCEEDED : K4A_RESULT_FAILED;
}

EXPORT void k4a_device_close(device_t *device) { free(device); }

EXPORT int k4a_device_start_cameras(device_t *device, const k4a_device_configuration_t *config) {
    /* Body tracking wants the narrow unbinned depth at 30 frames/s, no colour. */
    if (!device || !config || config->depth_mode != 2 || config->camera_fps != 2 ||
        config->color_resolution != 0 || !plugged_in())
        return K4A_RESULT_FAILED;
    device->started = true;
    device->start_usec = now_usec();
    device->next_frame_usec = device->start_usec;
    return K4A_RESULT_SUCCEEDED;
}

EXPORT void k4a_device_stop_cameras(device_t *device) { if (device) device->started = false; }

EXPORT int k4a_device_get_calibration(device_t *device, int depth_mode, int color_resolution,
                                      k4a_calibration_t *calibration) {
    if (!device || !calibration || depth_mode != 2 || color_resolution != 0) return K4A_RESULT_FAILED;
    memset(calibration, 0, sizeof *calibration);
    uint32_t magic = CALIBRATION_MAGIC;
    memcpy(calibration->bytes, &magic, sizeof magic);
    return K4A_RESULT_SUCCEEDED;
}

EXPORT int k4a_device_get_capture(device_t *device, capture_t **capture, int32_t timeout_ms) {
    if (!device || !device->started || !capture || !plugged_in()) return K4A_WAIT_RESULT_FAILED;
    uint64_t now = now_usec();
    if (device->next_frame_usec > now) {
        uint64_t wait = device->next_frame_usec - now;
        if (timeout_ms >= 0 && wait > (uint64_t)timeout_ms * 1000u) {
            sleep_usec((uint64_t)timeout_ms * 1000u);
            return K4A_WAIT_RESULT_TIMEOUT;
        }
        sleep_usec(wait);
    }
    capture_t *made = malloc(sizeof *made);
    if (!made) return K4A_WAIT_RESULT_FAILED;
    made->magic = CAPTURE_MAGIC;
    made->timestamp_usec = device->next_frame_usec - device->start_usec;
    device->next_frame_usec += 33333;
    *capture = made;
    return K4A_WAIT_RESULT_SUCCEEDED;
}

EXPORT void k4a_capture_release(capture_t *capture) {
    if (capture) capture->magic = 0;
    free(capture);
}

EXPORT int k4a_device_get_serialnum(device_t *device, char *serial, size_t *size) {
    const char *number = "000123412312";
    size_t needed = strlen(number) + 1;
    if (!device || !size) return 1;
    if (!serial || *size < needed) { *size = needed; return 2; }
    memcpy(serial, number, needed);
    *size = needed;
    return 0;
}

#endif /* DOUBLE_K4A */

#ifdef DOUBLE_K4ABT

#if K4ABT_LAYOUT == 10
typedef struct { int sensor_orientation, processing_mode; int32_t gpu_device_id; } k4abt_tracker_configuration_t;
_Static_assert(sizeof(k4abt_tracker_configuration_t) == 12, "1.0 configuration");
#elif K4ABT_LAYOUT == 11
typedef struct { int sensor_orientation, processing_mode; int32_t gpu_device_id; const char *model_path; } k4abt_tracker_configuration_t;
_Static_assert(sizeof(k4abt_tracker_configuration_t) == 24, "1.1 configuration");
#else
#error "K4ABT_LAYOUT must be 10 or 11"
#endif

#define QUEUE 3
typedef struct { uint64_t queued[QUEUE]; int count; } tracker_t;
typedef struct { uint64_t timestamp_usec; } frame_t;

static int last_processing_mode = -1;
static int creates = 0;

/* What the bridge passed, for the test to check. */
EXPORT int k4abt_double_last_processing_mode(void) { return last_processing_mode; }
EXPORT int k4abt_double_layout(void) { return K4ABT_LAYOUT; }
EXPORT int k4abt_double_creates(void) { return creates; }

EXPORT int k4abt_tracker_create(const k4a_calibration_t *calibration, k4abt_tracker_configuration_t config,
                                tracker_t **tracker) {
    uint32_t magic = 0;
    if (!calibration || !tracker) return K4A_RESULT_FAILED;
    memcpy(&magic, calibration->bytes, sizeof magic);
    int modes = K4ABT_LAYOUT == 10 ? 2 : 5;
    /* A configuration read in the wrong layout is garbage: refuse it, as the test must see. */
    if (magic != CALIBRATION_MAGIC || config.sensor_orientation != 0 || config.processing_mode < 0 ||
        config.processing_mode >= modes || config.gpu_device_id != 0)
        return K4A_RESULT_FAILED;
#if K4ABT_LAYOUT == 11
    if (config.model_path != NULL) return K4A_RESULT_FAILED;
#endif
    last_processing_mode = config.processing_mode;
    creates++;
    *tracker = calloc(1, sizeof(tracker_t));
    return *tracker ? K4A_RESULT_SUCCEEDED : K4A_RESULT_FAILED;
}

EXPORT void k4abt_tracker_set_temporal_smoothing(tracker_t *tracker, float factor) { (void)tracker; (void)factor; }
EXPORT void k4abt_tracker_shutdown(tracker_t *tracker) { if (tracker) tracker->count = 0; }
EXPORT void k4abt_tracker_destroy(tracker_t *tracker) { free(tracker); }

EXPORT int k4abt_tracker_enqueue_capture(tracker_t *tracker, const capture_t *capture, int32_t timeout_ms) {
    (void)timeout_ms;
    if (!tracker || !capture || capture->magic != CAPTURE_MAGIC) return K4A_WAIT_RESULT_FAILED;
    if (tracker->count == QUEUE) return K4A_WAIT_RESULT_TIMEOUT;
    tracker->queued[tracker->count++] = capture->timestamp_usec;
    return K4A_WAIT_RESULT_SUCCEEDED;
}

EXPORT int k4abt_tracker_pop_result(tracker_t *tracker, frame_t **frame, int32_t timeout_ms) {
    (void)timeout_ms;
    if (!tracker || !frame) return K4A_WAIT_RESULT_FAILED;
    if (tracker->count == 0) return K4A_WAIT_RESULT_TIMEOUT;
    frame_t *made = malloc(sizeof *made);
    if (!made) return K4A_WAIT_RESULT_FAILED;
    made->timestamp_usec = tracker->queued[0];
    memmove(tracker->queued, tracker->queued + 1, sizeof(uint64_t) * (size_t)(--tracker->count));
    *frame = made;
    return K4A_WAIT_RESULT_SUCCEEDED;
}

EXPORT void k4abt_frame_release(frame_t *frame) { free(frame); }
EXPORT uint32_t k4abt_frame_get_num_bodies(const frame_t *frame) { return frame ? 1 : 0; }
EXPORT uint32_t k4abt_frame_get_body_id(const frame_t *frame, uint32_t index) {
    return frame && index == 0 ? 1 : 0xFFFFFFFFu;
}
EXPORT uint64_t k4abt_frame_get_device_timestamp_usec(const frame_t *frame) { return frame ? frame->timestamp_usec : 0; }

/* A T-pose 2.5 m in front of a level sensor 1 m up, facing it; depth camera frame, mm: +X to the
   image's right (the person's left), +Y down, +Z away from the sensor. */
static const float T_POSE[32][3] = {
    {0, 0, 2500},       {0, -200, 2500},    {0, -400, 2500},    {0, -550, 2500},     /* pelvis .. neck */
    {50, -500, 2500},   {180, -500, 2500},  {450, -500, 2500},  {700, -500, 2500},   /* left clavicle .. wrist */
    {780, -500, 2500},  {860, -500, 2500},  {760, -500, 2460},                       /* left hand, tip, thumb */
    {-50, -500, 2500},  {-180, -500, 2500}, {-450, -500, 2500}, {-700, -500, 2500},  /* right */
    {-780, -500, 2500}, {-860, -500, 2500}, {-760, -500, 2460},
    {100, 0, 2500},     {100, 450, 2500},   {100, 900, 2500},   {100, 950, 2380},    /* left leg */
    {-100, 0, 2500},    {-100, 450, 2500},  {-100, 900, 2500},  {-100, 950, 2380},   /* right leg */
    {0, -700, 2500},    {0, -690, 2400},    {32, -720, 2415},   {75, -700, 2500},    /* head, nose, left eye, ear */
    {-32, -720, 2415},  {-75, -700, 2500},                                            /* right eye, ear */
};

EXPORT int k4abt_frame_get_body_skeleton(const frame_t *frame, uint32_t index, k4abt_skeleton_t *skeleton) {
    if (!frame || index != 0 || !skeleton) return K4A_RESULT_FAILED;
    for (int i = 0; i < 32; i++) {
        skeleton->joints[i].position = (float3_t){T_POSE[i][0], T_POSE[i][1], T_POSE[i][2]};
        skeleton->joints[i].orientation = (quaternion_t){1, 0, 0, 0};
        skeleton->joints[i].confidence_level = 2;
    }
    return K4A_RESULT_SUCCEEDED;
}

#endif /* DOUBLE_K4ABT */
