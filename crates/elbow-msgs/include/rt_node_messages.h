/* rt-node message layouts for C and C++ subscribers (MSG_VERSION 2).
 *
 * Mirrors crates/elbow-msgs/src/lib.rs field for field; tests/messages_c_layout.rs compiles
 * this header and checks every size and offset against the Rust definitions.
 * All payloads are little-endian, fixed-size, no pointers. The iceoryx2 type names of the
 * services are "EmgFrame", "JointState" and "TorqueSample" (the struct names below).
 */
#ifndef RT_NODE_MESSAGES_H
#define RT_NODE_MESSAGES_H

#include <stdint.h>

#define RT_NODE_MSG_VERSION 2u
#define RT_NODE_MAX_CHANNELS 16
#define RT_NODE_MAX_SAMPLES_PER_FRAME 32
#define RT_NODE_MAX_MUSCLES 8

/* TorqueSample.status bits */
#define RT_NODE_STATUS_VALID 0x01u          /* fit for control */
#define RT_NODE_STATUS_EMG_STALE 0x02u      /* no new EMG within the timeout */
#define RT_NODE_STATUS_ANGLE_STALE 0x04u    /* no new joint state within the timeout */
#define RT_NODE_STATUS_CHANNEL_FAULT 0x08u  /* a mapped channel is NaN/Inf, saturated or flat */
#define RT_NODE_STATUS_CLAMPED 0x10u        /* torque limited to the configured bound */
#define RT_NODE_STATUS_OVERRUN 0x20u        /* the tick finished late */
#define RT_NODE_STATUS_NOT_NORMALIZED 0x40u /* no MVC for a mapped channel */
#define RT_NODE_STATUS_WARMUP 0x80u         /* filters still settling */
#define RT_NODE_STATUS_ANGLE_FAULT 0x100u   /* angle or velocity non-finite, implausible or too fast */
#define RT_NODE_STATUS_CLOCK_SKEW 0x200u    /* joint state stamped on another clock than the EMG */
#define RT_NODE_STATUS_EMG_OVERFLOW 0x400u  /* more EMG in one tick than the node processes */

/* Service "emg/raw". */
typedef struct EmgFrame {
    uint64_t seq;
    uint64_t t_ns;          /* CLOCK_MONOTONIC of the first sample, ns */
    float sample_rate_hz;
    uint32_t n_channels;    /* <= 16 */
    uint32_t n_samples;     /* <= 32 */
    uint32_t reserved;
    float samples[RT_NODE_MAX_SAMPLES_PER_FRAME * RT_NODE_MAX_CHANNELS]; /* [s*16 + c], volts */
} EmgFrame;

/* Service "elbow/joint_state". */
typedef struct JointState {
    uint64_t seq;
    uint64_t t_ns;
    double angle_rad;       /* elbow flexion, 0 = full extension */
    double velocity_rad_s;
} JointState;

/* Service "elbow/torque", one per 1 ms tick. */
typedef struct TorqueSample {
    uint64_t seq;           /* from 0 */
    uint64_t t_ns;          /* the tick's scheduled time */
    uint64_t emg_t_ns;      /* newest EMG sample used, 0 = none yet */
    double torque_nm;       /* net elbow muscle torque, flexion positive */
    double flexor_nm;
    double extensor_nm;
    double angle_rad;
    uint32_t status;        /* RT_NODE_STATUS_* bits */
    uint32_t n_muscles;
    float activation[RT_NODE_MAX_MUSCLES]; /* TRIlong, TRIlat, TRImed, BIClong, BICshort, BRA */
    float force_n[RT_NODE_MAX_MUSCLES];
} TorqueSample;

#endif /* RT_NODE_MESSAGES_H */
