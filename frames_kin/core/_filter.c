/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * filter_batch: the compiled twin of core.attitude.batch.filter_run, i.e. aiding.AttitudeFilter's
 * update/add_mag over whole arrays, with the excursion gate off (accel_rejection_deg 0, the
 * default; with the gate on the Python loop runs). The integrator is stepped as
 * AttitudeIntegrator.update does, through _integrator.h: its hot path, or else its Python
 * _update_slow.
 *
 * Each function repeats its Python twin operation for operation and in the same order
 * (lowpass.py, rest.py, gyro_bias.py, mag_heading.py, aiding.py; built with
 * -ffp-contract=off, the same libm), so the numbers are the Python ones bit for bit
 * (test/test_filter_kernel.py). gcc merges the cos and sin of the heading into glibc's sincos,
 * which computes each with the code of cos and sin. Python's min/max of two numbers return the first unless the second
 * is strictly smaller/larger: PMIN/PMAX below do the same, NaN included.
 */
#include "_filter.h"

#include <structmember.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "_integrator.h"
#include "fk_args.h"
#include "fk_quat.h"

#define HOT FK_INLINE
#define PMIN(a, b) ((b) < (a) ? (b) : (a))
#define PMAX(a, b) ((b) > (a) ? (b) : (a))

/* ---------------------------------------------------------------- lowpass.LowPass ---- */

/* A pure function of dt, remembered for the last two dt values: stamps rounded to the
 * nanosecond alternate between two periods, and tan/exp are most of a step's cost. */
typedef struct {
    double dt[2], v[5][2];
    int n, next;
} Memo;

typedef struct {
    int n;
    double tau, dt, coef[5];
    int has_coef, has_s, seeded;    /* has_s: s0 is not None */
    long long count;
    double s0[9], s1[9], sum[9], y[9];
    Memo memo;
} LP;

HOT int
memo_get(const Memo *m, double dt, double *out, int k)
{
    for (int i = 0; i < m->n; i++)
        if (m->dt[i] == dt) {
            for (int j = 0; j < k; j++)
                out[j] = m->v[j][i];
            return 1;
        }
    return 0;
}

static void
memo_put(Memo *m, double dt, const double *v, int k)
{
    int i = m->next;
    m->dt[i] = dt;
    for (int j = 0; j < k; j++)
        m->v[j][i] = v[j];
    m->next = 1 - i;
    if (m->n < 2)
        m->n++;
}

static void
lp_reset(LP *f)
{
    f->dt = 0.0;
    f->has_coef = f->has_s = f->seeded = 0;
    f->count = 0;
    for (int i = 0; i < 9; i++)
        f->s0[i] = f->s1[i] = f->sum[i] = f->y[i] = 0.0;
}

static void
lp_init(LP *f, int n, double tau)
{
    f->n = n;
    f->tau = tau;
    f->memo.n = f->memo.next = 0;
    lp_reset(f);
}

static void
butterworth2(double tau, double dt, double *c5)
{
    if (tau < 0.5 * dt) {
        c5[0] = 1.0;
        c5[1] = c5[2] = c5[3] = c5[4] = 0.0;
        return;
    }
    double c = tan(M_PI * (sqrt(2.0) / (2.0 * M_PI * tau)) * dt);
    double d = c * c + sqrt(2.0) * c + 1.0;
    double b0 = c * c / d;
    c5[0] = b0;
    c5[1] = 2.0 * b0;
    c5[2] = b0;
    c5[3] = 2.0 * (c * c - 1.0) / d;
    c5[4] = (1.0 - sqrt(2.0) * c + c * c) / d;
}

static void
lp_coefficients(LP *f, double dt)
{
    double old[5];
    int had = f->has_coef;
    memcpy(old, f->coef, sizeof(old));
    if (!memo_get(&f->memo, dt, f->coef, 5)) {
        butterworth2(f->tau, dt, f->coef);
        memo_put(&f->memo, dt, f->coef, 5);
    }
    f->has_coef = 1;
    f->dt = dt;
    if (had && f->has_s) {
        for (int i = 0; i < f->n; i++) {
            f->s0[i] = f->s0[i] + (old[0] - f->coef[0]) * f->y[i];
            f->s1[i] = f->s1[i] + (old[1] - f->coef[1] - old[3] + f->coef[3]) * f->y[i];
        }
    }
}

static void
lp_start_at(LP *f, const double *x_in, double dt)
{
    double x[9];
    memcpy(x, x_in, f->n * sizeof(double));
    lp_coefficients(f, dt);
    const double *c = f->coef;
    for (int i = 0; i < f->n; i++) {
        f->s0[i] = x[i] * (1.0 - c[0]);
        f->s1[i] = x[i] * (c[2] - c[4]);
        f->y[i] = x[i];
    }
    f->has_s = 1;
}

static void
lp_seed(LP *f, const double *x)
{
    lp_reset(f);
    memcpy(f->y, x, f->n * sizeof(double));
    f->seeded = 1;
}

/* LowPass.step; the output is f->y */
HOT const double *
lp_step(LP *f, const double *x, double dt)
{
    int n = f->n;
    if (!f->has_s && f->seeded) {
        if (dt <= 0.0)
            return f->y;
        lp_start_at(f, f->y, dt);
    }
    if (!f->has_s) {
        f->count += 1;
        for (int i = 0; i < n; i++)
            f->sum[i] = f->sum[i] + x[i];
        for (int i = 0; i < n; i++)
            f->y[i] = f->sum[i] / (double)f->count;
        if (dt > 0.0 && (double)f->count * dt >= f->tau)
            lp_start_at(f, f->y, dt);
        return f->y;
    }
    if (dt <= 0.0)
        return f->y;
    if (dt != f->dt)
        lp_coefficients(f, dt);
    const double *c = f->coef;
    for (int i = 0; i < n; i++) {
        double y = c[0] * x[i] + f->s0[i];
        f->s0[i] = c[1] * x[i] - c[3] * y + f->s1[i];
        f->s1[i] = c[2] * x[i] - c[4] * y;
        f->y[i] = y;
    }
    return f->y;
}

/* ------------------------------------------------------------- rest.RestDetector ---- */

typedef struct {
    double gyro_threshold, accel_threshold, min_duration, max_rate;
    LP lp_w, lp_f;
    double gyro_lp[3], steady_t;
    int at_rest;
} Rest;

static void
rest_reset(Rest *r)
{
    lp_reset(&r->lp_w);
    lp_reset(&r->lp_f);
    r->gyro_lp[0] = r->gyro_lp[1] = r->gyro_lp[2] = 0.0;
    r->steady_t = 0.0;
    r->at_rest = 0;
}

HOT void
rest_gyro(Rest *r, const double *w, double dt)
{
    const double *lp = lp_step(&r->lp_w, w, dt);
    double d0 = w[0] - lp[0], d1 = w[1] - lp[1], d2 = w[2] - lp[2];
    double m = r->max_rate;
    if (d0 * d0 + d1 * d1 + d2 * d2 >= r->gyro_threshold * r->gyro_threshold
        || !(-m <= lp[0] && lp[0] <= m && -m <= lp[1] && lp[1] <= m && -m <= lp[2] && lp[2] <= m)) {
        r->steady_t = 0.0;
        r->at_rest = 0;
    }
    memcpy(r->gyro_lp, lp, 3 * sizeof(double));
}

HOT void
rest_accel(Rest *r, const double *f, double dt)
{
    const double *lp = lp_step(&r->lp_f, f, dt);
    double d0 = f[0] - lp[0], d1 = f[1] - lp[1], d2 = f[2] - lp[2];
    if (d0 * d0 + d1 * d1 + d2 * d2 >= r->accel_threshold * r->accel_threshold) {
        r->steady_t = 0.0;
        r->at_rest = 0;
    } else {
        r->steady_t += dt;
        if (r->steady_t >= r->min_duration)
            r->at_rest = 1;
    }
}

/* ------------------------------------------------------- gyro_bias.BiasEstimator ---- */

typedef struct {
    double sigma_init, forgetting_time, clip, sigma_motion, vertical_factor, sigma_rest, sigma_forget;
    double b[3], P[3][3];
} Bias;

static void
bias_reset(Bias *k, const double *b0)
{
    memcpy(k->b, b0, 3 * sizeof(double));
    double p0 = k->sigma_init * k->sigma_init;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            k->P[i][j] = i == j ? p0 : 0.0;
}

static void
inverse3(double A[3][3], double out[3][3])
{
    double a = A[0][0], b = A[0][1], c = A[0][2], d = A[1][0], e = A[1][1], f = A[1][2];
    double g = A[2][0], h = A[2][1], i = A[2][2];
    double A0 = e * i - f * h, B0 = -(d * i - f * g), C0 = d * h - e * g;
    double det = a * A0 + b * B0 + c * C0;
    double r = 1.0 / det;
    out[0][0] = A0 * r;
    out[0][1] = -(b * i - c * h) * r;
    out[0][2] = (b * f - c * e) * r;
    out[1][0] = B0 * r;
    out[1][1] = (a * i - c * g) * r;
    out[1][2] = -(a * f - c * d) * r;
    out[2][0] = C0 * r;
    out[2][1] = -(a * h - b * g) * r;
    out[2][2] = (a * e - b * d) * r;
}

/* BiasEstimator.update; H NULL skips the measurement */
static void
bias_update(Bias *k, double dt, double H[3][3], const double *e_in, int at_rest)
{
    double (*P)[3] = k->P;
    double v = k->sigma_forget * k->sigma_forget * dt / k->forgetting_time;
    double p0 = k->sigma_init * k->sigma_init;
    for (int i = 0; i < 3; i++)
        if (P[i][i] < p0)
            P[i][i] += v;
    if (H == NULL || v <= 0.0)
        return;
    double W[3];
    if (at_rest) {
        double s = k->sigma_rest * k->sigma_rest;
        double w = s * s / v + s;
        W[0] = W[1] = W[2] = w;
    } else {
        double s = k->sigma_motion * k->sigma_motion;
        double w = s * s / v + s;
        W[0] = W[1] = w;
        W[2] = w / PMAX(k->vertical_factor, 1e-10);
    }
    double c = k->clip, e[3];
    for (int i = 0; i < 3; i++)
        e[i] = PMIN(PMAX(e_in[i], -c), c);
    double PHt[3][3], S[3][3], Si[3][3], K[3][3], KH[3][3], Pn[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            PHt[i][j] = P[i][0] * H[j][0] + P[i][1] * H[j][1] + P[i][2] * H[j][2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            S[i][j] = H[i][0] * PHt[0][j] + H[i][1] * PHt[1][j] + H[i][2] * PHt[2][j];
    for (int i = 0; i < 3; i++)
        S[i][i] += W[i];
    inverse3(S, Si);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            K[i][j] = PHt[i][0] * Si[0][j] + PHt[i][1] * Si[1][j] + PHt[i][2] * Si[2][j];
    for (int i = 0; i < 3; i++)
        k->b[i] = PMIN(PMAX(k->b[i] + K[i][0] * e[0] + K[i][1] * e[1] + K[i][2] * e[2], -c), c);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            KH[i][j] = K[i][0] * H[0][j] + K[i][1] * H[1][j] + K[i][2] * H[2][j];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            Pn[i][j] = P[i][j] - (KH[i][0] * P[0][j] + KH[i][1] * P[1][j] + KH[i][2] * P[2][j]);
    memcpy(k->P, Pn, sizeof(Pn));
}

/* ---------------------------------------------------------- mag_heading.MagHeading ---- */

typedef struct {
    double tau, declination, current_tau, ref_tau, norm_threshold, dip_threshold, new_time,
        new_first_time, new_min_rate, min_undisturbed_time, max_rejection_time, rejection_factor;
    int reject;
    LP lp;
    double delta, k_init, last_dis;
    int disturbed, rejected, provisional, wrong_axes, axes_ok, has_yaw;
    double ref_norm, ref_dip, undisturbed_t, reject_t, cand_norm, cand_dip, cand_t, cand_steady_t;
    double yaw, az, turn, along;    /* the axes check (mag_heading.MagHeading._check_axes) */
    Memo k_memo, kref_memo;
} Mag;

static void
mag_reset(Mag *g, double delta, int known)
{
    lp_reset(&g->lp);
    g->delta = delta;
    g->k_init = known ? 0.0 : 1.0;
    g->disturbed = 1;
    g->ref_norm = g->ref_dip = g->undisturbed_t = 0.0;
    g->reject_t = -1.0;
    g->cand_norm = -1.0;
    g->cand_dip = g->cand_t = g->cand_steady_t = 0.0;
    g->provisional = 0;
    g->rejected = 0;
    g->last_dis = 0.0;
    g->wrong_axes = g->axes_ok = g->has_yaw = 0;
    g->az = g->turn = g->along = 0.0;
}

/* mag_heading.gain; memo (NULL or one per tau) remembers the exp */
static double
gain(double tau, double dt, Memo *memo)
{
    if (tau < 0.0)
        return 0.0;
    if (tau == 0.0)
        return 1.0;
    double k;
    if (memo && memo_get(memo, dt, &k, 1))
        return k;
    k = 1.0 - exp(-dt / tau);
    if (memo)
        memo_put(memo, dt, &k, 1);
    return k;
}

static double
wrap(double a)
{
    if (a > M_PI)
        return a - 2.0 * M_PI;
    if (a < -M_PI)
        return a + 2.0 * M_PI;
    return a;
}

/* mag_heading.AXES_TURN, AXES_RATIO, AXES_MIN_RATE */
#define AXES_TURN (0.5 * M_PI)
#define AXES_RATIO 1.5
#define AXES_MIN_RATE (2.0 * M_PI / 180.0)

static void
check_axes(Mag *g, const double *m, double yaw, double gyro_lp_norm)
{
    double az = atan2(m[1], m[0]);
    if (g->has_yaw && gyro_lp_norm >= AXES_MIN_RATE) {
        double dy = wrap(yaw - g->yaw), da = wrap(az - g->az);
        if (dy > 0.0) {
            g->turn += dy;
            g->along += da;
        } else if (dy < 0.0) {
            g->turn -= dy;
            g->along -= da;
        }
        if (g->turn >= AXES_TURN) {
            g->wrong_axes = g->along > AXES_RATIO * g->turn || -g->along > AXES_RATIO * g->turn;
            g->axes_ok = !g->wrong_axes;
            g->turn = g->along = 0.0;
        }
    }
    g->yaw = yaw;
    g->az = az;
    g->has_yaw = 1;
}

static void
mag_update(Mag *g, const double *m, double dt, double gyro_lp_norm, double yaw)
{
    check_axes(g, m, yaw, gyro_lp_norm);
    double n = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    double k = gain(g->tau, dt, &g->k_memo);
    if (g->reject) {
        double nd[2] = {n, asin(PMAX(-1.0, PMIN(1.0, m[2] / n)))};
        if (g->current_tau > 0.0) {
            const double *y = lp_step(&g->lp, nd, dt);
            nd[0] = y[0];
            nd[1] = y[1];
        }
        double norm = nd[0], dip = nd[1];
        double nth = g->norm_threshold, dth = g->dip_threshold;
        double kref = gain(g->ref_tau, dt, &g->kref_memo);
        int no_ref = g->ref_norm == 0.0;
        if (fabs(norm - g->ref_norm) < nth * g->ref_norm && fabs(dip - g->ref_dip) < dth) {
            g->undisturbed_t += dt;
            if (g->undisturbed_t >= g->min_undisturbed_time) {
                g->disturbed = 0;
                g->ref_norm += kref * (norm - g->ref_norm);
                g->ref_dip += kref * (dip - g->ref_dip);
            }
        } else {
            g->undisturbed_t = 0.0;
            g->disturbed = 1;
        }
        if (fabs(norm - g->cand_norm) < nth * g->cand_norm && fabs(dip - g->cand_dip) < dth) {
            if (gyro_lp_norm >= g->new_min_rate)
                g->cand_t += dt;
            g->cand_steady_t += dt;
            g->cand_norm += kref * (norm - g->cand_norm);
            g->cand_dip += kref * (dip - g->cand_dip);
            double first = g->new_first_time;
            if (g->disturbed && (g->cand_t >= g->new_time
                                 || ((no_ref || g->provisional) && g->cand_t >= first)
                                 || (no_ref && g->cand_steady_t >= first))) {
                g->ref_norm = g->cand_norm;
                g->ref_dip = g->cand_dip;
                g->provisional = g->cand_t < first;
                g->disturbed = 0;
                g->undisturbed_t = g->min_undisturbed_time;
            } else if (g->provisional && !g->disturbed && g->cand_t >= first) {
                g->provisional = 0;
            }
        } else {
            g->cand_t = 0.0;
            g->cand_steady_t = 0.0;
            g->cand_norm = norm;
            g->cand_dip = dip;
        }
        g->rejected = 0;
        if (no_ref) {
            /* nothing to reject against yet: the field is used */
        } else if (g->disturbed) {
            if (g->reject_t <= g->max_rejection_time) {
                g->reject_t += dt;
                k = 0.0;
                g->rejected = 1;
            } else {
                k /= g->rejection_factor;
            }
        } else {
            g->reject_t = PMAX(g->reject_t - g->rejection_factor * dt, 0.0);
            if (g->provisional && gyro_lp_norm >= g->new_min_rate) {
                k = 0.0;
                g->rejected = 1;
            }
        }
    }
    if (g->wrong_axes) {
        k = 0.0;
        g->rejected = 1;
    }
    double dis = wrap(g->declination - atan2(m[1], m[0]) - g->delta);
    g->last_dis = dis;
    if (g->k_init != 0.0 && !g->rejected) {
        if (k < g->k_init)
            k = g->k_init;
        g->k_init = g->k_init / (g->k_init + 1.0);
        if (g->k_init * g->tau < dt)
            g->k_init = 0.0;
    }
    g->delta = wrap(g->delta + k * dis);
}

/* -------------------------------------------------------- aiding.AttitudeFilter ---- */

enum { C_ACCEL_MISSING, C_ACCEL_REJECTED, C_MAG_APPLIED, C_MAG_REJECTED, C_MAG_INVALID,
       C_MAG_OUT_OF_ORDER, C_MAG_STALE, C_AWAITING_HEADING, C_MAG_WRONG_AXES, N_COUNTS };

/* The parameter block of filter_batch, in its order: (enum name, name in Python). One list
 * makes both the P_* index and FILTER_PARAM_NAMES, by which aiding.AttitudeFilter._kernel_params
 * orders its numbers (the two sets of names are held equal at import). */
#define FILTER_PARAMS(X)                            \
    X(ONLINE_BIAS, "online_bias")                   \
    X(USE_MAG, "use_mag")                           \
    X(ACC_TAU, "acc_tau")                           \
    X(MAG_TAU, "mag_tau")                           \
    X(ACC_FLOOR, "acc_floor")                       \
    X(MAG_FLOOR, "mag_floor")                       \
    X(MAG_MAX_AGE, "mag_max_age")                   \
    X(P_INCL0, "p_incl0")                           \
    X(P_HEAD0, "p_head0")                           \
    X(B_SIGMA_INIT, "bias_sigma_init")              \
    X(B_FORGET, "bias_forgetting_time")             \
    X(B_CLIP, "bias_clip")                          \
    X(B_SIGMA_MOTION, "bias_sigma_motion")          \
    X(B_VERTICAL, "bias_vertical_factor")           \
    X(B_SIGMA_REST, "bias_sigma_rest")              \
    X(B_SIGMA_FORGET, "bias_sigma_forget")          \
    X(R_TAU_W, "rest_tau_gyro")                     \
    X(R_TAU_F, "rest_tau_accel")                    \
    X(R_GYRO, "rest_gyro_threshold")                \
    X(R_ACCEL, "rest_accel_threshold")              \
    X(R_MIN, "rest_min_duration")                   \
    X(R_MAX, "rest_max_rate")                       \
    X(M_TAU, "heading_tau")                         \
    X(M_DECL, "heading_declination")                \
    X(M_CUR_TAU, "heading_current_tau")             \
    X(M_REF_TAU, "heading_ref_tau")                 \
    X(M_NORM, "heading_norm_threshold")             \
    X(M_DIP, "heading_dip_threshold")               \
    X(M_NEW, "heading_new_time")                    \
    X(M_NEW_FIRST, "heading_new_first_time")        \
    X(M_NEW_RATE, "heading_new_min_rate")           \
    X(M_MIN_UNDIST, "heading_min_undisturbed_time") \
    X(M_MAX_REJ, "heading_max_rejection_time")      \
    X(M_REJ_FACTOR, "heading_rejection_factor")     \
    X(M_REJECT, "heading_reject")                   \
    X(LP_ACC, "lp_acc_tau")                         \
    X(LP_R, "lp_R_tau")                             \
    X(LP_RB, "lp_Rb_tau")                           \
    X(MAG_JUMP, "mag_jump_ns")                      \
    X(MAG_BIAS_TAU, "mag_bias_tau")

#define P_ENUM(id, name) P_##id,
enum { FILTER_PARAMS(P_ENUM) N_PARAMS };
#undef P_ENUM

/* one queued magnetometer sample: its stamp (ns) and field (body axes) */
typedef struct {
    long long s;
    double m[3];
} MagEntry;

/* (stamp, q_incl, q_frd_gyr, gyro_lp) per accepted IMU sample, mag_max_age back
 * (AttitudeFilter._hist): live entries [head, n) of arrays of cap; q holds 8 doubles a row */
typedef struct {
    long long *t;
    double *q, *g;
    Py_ssize_t head, n, cap;
} Hist;

typedef struct {
    Base *it;
    int online_bias, use_mag, known;
    double acc_tau, mag_tau, acc_floor, mag_floor, mag_max_age, p_incl0, p_head0, mag_jump_ns, mag_bias_tau;
    LP acc_lp, R_lp, Rb_lp;
    Rest rest;
    Bias kf;
    Mag mag;
    double q_incl[4], q[4], P_incl, P_head;
    int aided_once, has_mag_stamp, heading_found;
    long long mag_stamp, t_aided;
    /* the magnetometer queue (AttitudeFilter._mags, _parked): queued [qhead, qpark), parked
     * [qpark, qtail) (fields that jumped back: a new epoch, taken when the IMU's stamps jump back
     * too), in arrays of qcap entries */
    MagEntry *queue;
    Py_ssize_t qhead, qpark, qtail, qcap;
    int mag_received;
    long long counts[N_COUNTS];
    /* the status codes (integrator.STATUS_CODE) and the flags the step needs */
    PyObject *codes;
    long code_accepted, n_accepted, code_jump, code_wait;
    int explicit_initial;
    int pending;                /* a magnetometer step composed q (done lazily: see filter_update) */
    Memo acc_memo, mag_memo;    /* the gains of the two variance corrections */
    Hist hist;
} Filt;

static void
hist_free(Hist *h)
{
    PyMem_Free(h->t);
    PyMem_Free(h->q);
    PyMem_Free(h->g);
    h->t = NULL;
    h->q = h->g = NULL;
    h->head = h->n = h->cap = 0;
}

/* room for one more queue entry: the live entries moved to the front, or the array doubled */
static int
queue_room(Filt *F)
{
    if (F->qtail < F->qcap)
        return 0;
    Py_ssize_t live = F->qtail - F->qhead;
    if (F->qhead > 0 && live <= F->qcap / 2) {
        memmove(F->queue, F->queue + F->qhead, live * sizeof(MagEntry));
        F->qpark -= F->qhead;
        F->qtail = live;
        F->qhead = 0;
        return 0;
    }
    Py_ssize_t cap = F->qcap ? 2 * F->qcap : 16;
    MagEntry *q = PyMem_Realloc(F->queue, cap * sizeof(MagEntry));
    if (q == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    F->queue = q;
    F->qcap = cap;
    return 0;
}

/* room for one more entry: the live window moved to the front, or the arrays doubled */
static int
hist_room(Hist *h)
{
    if (h->n < h->cap)
        return 0;
    Py_ssize_t live = h->n - h->head;
    if (h->head > 0 && live <= h->cap / 2) {
        memmove(h->t, h->t + h->head, live * sizeof(long long));
        memmove(h->q, h->q + 8 * h->head, 8 * live * sizeof(double));
        memmove(h->g, h->g + 3 * h->head, 3 * live * sizeof(double));
        h->head = 0;
        h->n = live;
        return 0;
    }
    Py_ssize_t cap = h->cap ? 2 * h->cap : 64;
    long long *t = PyMem_Realloc(h->t, cap * sizeof(long long));
    if (t != NULL)
        h->t = t;
    double *q = t != NULL ? PyMem_Realloc(h->q, 8 * cap * sizeof(double)) : NULL;
    if (q != NULL)
        h->q = q;
    double *g = q != NULL ? PyMem_Realloc(h->g, 3 * cap * sizeof(double)) : NULL;
    if (g == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    h->g = g;
    h->cap = cap;
    return 0;
}

/* AttitudeFilter._compose with the integrator's q_at_stamp given */
HOT void
compose_from(Filt *F, const double *qa)
{
    double q[4];
    fk_qmul(F->q_incl, qa, q);
    double d = F->mag.delta;
    if (d != 0.0) {
        double h[4] = {cos(0.5 * d), 0.0, 0.0, sin(0.5 * d)};
        fk_qmul(h, q, F->q);
    } else {
        memcpy(F->q, q, sizeof(q));
    }
}

static int
compose(Filt *F)
{
    double qa[4];
    if (fk_q_at_stamp(F->it, qa) < 0)
        return -1;
    compose_from(F, qa);
    return 0;
}

static int
reset_filters(Filt *F, int known)
{
    F->q_incl[0] = 1.0;
    F->q_incl[1] = F->q_incl[2] = F->q_incl[3] = 0.0;
    bias_reset(&F->kf, F->it->bias);
    rest_reset(&F->rest);
    lp_reset(&F->acc_lp);
    lp_reset(&F->R_lp);
    lp_reset(&F->Rb_lp);
    F->known = known;
    mag_reset(&F->mag, 0.0, known);
    F->qhead = F->qpark;            /* the parked epoch is the queue now; the old one is dropped */
    F->qpark = F->qtail;
    F->mag_received = F->qhead < F->qpark;
    F->has_mag_stamp = 0;
    F->hist.head = F->hist.n;
    F->aided_once = 0;
    F->heading_found = 0;
    F->P_incl = !known ? F->p_incl0 : 0.0;
    F->P_head = known ? 0.0 : F->p_head0;
    return compose(F);
}

static void
bias_step(Filt *F, double dt, double ax, double ay, const double *q_g, int at_rest, const double *gyro_lp)
{
    const double *b = F->kf.b;
    double q6[4], r[9], rb[2], R[9], rbf[2];
    fk_qmul(F->q_incl, q_g, q6);
    fk_qmatrix(q6, r);
    rb[0] = r[0] * b[0] + r[1] * b[1] + r[2] * b[2];
    rb[1] = r[3] * b[0] + r[4] * b[1] + r[5] * b[2];
    memcpy(R, lp_step(&F->R_lp, r, dt), sizeof(R));
    memcpy(rbf, lp_step(&F->Rb_lp, rb, dt), sizeof(rbf));
    if (dt <= 0.0) {
        bias_update(&F->kf, dt, NULL, NULL, 0);
        return;
    }
    if (at_rest) {
        double I[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
        double e[3] = {gyro_lp[0] - b[0], gyro_lp[1] - b[1], gyro_lp[2] - b[2]};
        bias_update(&F->kf, dt, I, e, 1);
        return;
    }
    double H[3][3] = {{R[0], R[1], R[2]}, {R[3], R[4], R[5]}, {R[6], R[7], R[8]}};
    double e[3] = {ay / dt + rbf[0] - (R[0] * b[0] + R[1] * b[1] + R[2] * b[2]),
                   -ax / dt + rbf[1] - (R[3] * b[0] + R[4] * b[1] + R[5] * b[2]),
                   -(R[6] * b[0] + R[7] * b[1] + R[8] * b[2])};
    bias_update(&F->kf, dt, H, e, 0);
}

static void
feed(Filt *F, const double *f_g, double dt, const double *q_g, int at_rest, const double *gyro_lp)
{
    LP *acc = &F->acc_lp;
    if (F->known && !acc->has_s && acc->count == 0) {
        double n = sqrt(f_g[0] * f_g[0] + f_g[1] * f_g[1] + f_g[2] * f_g[2]);
        double cj[4] = {F->q_incl[0], -F->q_incl[1], -F->q_incl[2], -F->q_incl[3]};
        double down[3] = {0.0, 0.0, -n}, s[3];
        fk_qrotate(cj, down, s);
        lp_seed(acc, s);
    }
    double lp[3], u[3];
    memcpy(lp, lp_step(acc, f_g, dt), sizeof(lp));
    fk_qrotate(F->q_incl, lp, u);
    double n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (n == 0.0)
        return;
    double ax = u[0] / n, ay = u[1] / n, az = u[2] / n;
    double cw = sqrt(PMAX(0.5 * (1.0 - az), 0.0));
    double c[4], q[4];
    if (cw > 1e-6) {
        c[0] = cw;
        c[1] = -0.5 * ay / cw;
        c[2] = 0.5 * ax / cw;
        c[3] = 0.0;
    } else {
        c[0] = 0.0;
        c[1] = 1.0;
        c[2] = c[3] = 0.0;
    }
    fk_qmul(c, F->q_incl, q);
    double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++)
        F->q_incl[i] = q[i] / qn;
    /* _correct_variance */
    double k = dt > 0.0 ? gain(F->acc_tau, dt, &F->acc_memo) : 0.0;
    if (!acc->has_s)
        k = 1.0 / (double)(1 > acc->count ? 1 : acc->count);
    F->P_incl += k * (F->acc_floor - F->P_incl);
    if (F->online_bias)
        bias_step(F, dt, ax, ay, q_g, at_rest, gyro_lp);
}

HOT void
grow(Filt *F, double dt)
{
    double (*P)[3] = F->kf.P;
    double sh = P[0][0] + P[1][1];
    F->P_incl += 0.5 * sh * dt * dt + 2.0 * sqrt(0.5 * sh * F->P_incl) * dt;
    F->P_head += P[2][2] * dt * dt + 2.0 * sqrt(P[2][2] * F->P_head) * dt;
}

/* AttitudeFilter._remember, with the integrator's attitude qa (NULL: asked for here) */
static int
remember(Filt *F, const double *qa)
{
    Hist *h = &F->hist;
    double own[4];
    if (qa == NULL) {
        if (fk_q_at_stamp(F->it, own) < 0)
            return -1;
        qa = own;
    }
    if (hist_room(h) < 0)
        return -1;
    long long t = F->it->stamp_ns;
    h->t[h->n] = t;
    memcpy(h->q + 8 * h->n, F->q_incl, 4 * sizeof(double));
    memcpy(h->q + 8 * h->n + 4, qa, 4 * sizeof(double));
    memcpy(h->g + 3 * h->n, F->rest.gyro_lp, 3 * sizeof(double));
    h->n++;
    long long oldest = t - (long long)(F->mag_max_age * 1e9) - 1;
    while (h->t[h->head] < oldest)
        h->head++;
    return 0;
}

/* aiding.HEADING_BIAS_MAX_RATE, HEADING_BIAS_CLIP */
#define HEADING_BIAS_MAX_RATE (20.0 * M_PI / 180.0)
#define HEADING_BIAS_CLIP (5.0 * M_PI / 180.0)

/* AttitudeFilter._heading_bias: the heading loop's integral term into the vertical bias */
static void
heading_bias(Filt *F, const double *q6, double dt, double gyro_lp_norm)
{
    double T = F->mag_bias_tau;
    Mag *g = &F->mag;
    if (!(T > 0.0 && dt > 0.0) || !F->online_bias || F->rest.at_rest || g->k_init != 0.0 || !g->axes_ok ||
        (g->disturbed && g->ref_norm != 0.0) || !(AXES_MIN_RATE <= gyro_lp_norm && gyro_lp_norm < HEADING_BIAS_MAX_RATE))
        return;
    double r[9];
    fk_qmatrix(q6, r);
    const double *d = r + 6;    /* the levelled frame's down axis in body axes */
    double (*P)[3] = F->kf.P;
    double pv = (d[0] * (P[0][0] * d[0] + P[0][1] * d[1] + P[0][2] * d[2])
                 + d[1] * (P[1][0] * d[0] + P[1][1] * d[1] + P[1][2] * d[2])
                 + d[2] * (P[2][0] * d[0] + P[2][1] * d[1] + P[2][2] * d[2]));
    double s0 = F->kf.sigma_init;
    double e = PMIN(PMAX(g->last_dis, -HEADING_BIAS_CLIP), HEADING_BIAS_CLIP);
    double step = -e * dt / (T * T) * PMIN(pv / (s0 * s0), 1.0);
    double c = F->kf.clip;
    for (int i = 0; i < 3; i++)
        F->kf.b[i] = PMIN(PMAX(F->kf.b[i] + step * d[i], -c), c);
}

static int
mag_step(Filt *F, long long s, const double *m, double dt)
{
    /* AttitudeFilter._state_at: the state at the first IMU stamp at or after s */
    double q6[4], m_l[3], qa[4];
    const double *q_incl = F->q_incl, *q_g = qa, *g = F->rest.gyro_lp;
    Hist *h = &F->hist;
    if (h->n == h->head) {
        if (fk_q_at_stamp(F->it, qa) < 0)
            return -1;
    } else {
        Py_ssize_t i = h->n - 1;
        while (i > h->head && h->t[i - 1] >= s)
            i--;
        q_incl = h->q + 8 * i;
        q_g = h->q + 8 * i + 4;
        g = h->g + 3 * i;
    }
    fk_qmul(q_incl, q_g, q6);
    double g_norm = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    double yaw = atan2(2.0 * (q6[0] * q6[3] + q6[1] * q6[2]), 1.0 - 2.0 * (q6[2] * q6[2] + q6[3] * q6[3]));
    fk_qrotate(q6, m, m_l);
    int was = F->mag.wrong_axes;
    mag_update(&F->mag, m_l, dt, g_norm, yaw);
    if (F->mag.wrong_axes) {
        F->counts[C_MAG_WRONG_AXES] += 1;
        if (!was)
            F->P_head = PMAX(F->P_head, F->p_head0);
    } else if (F->mag.rejected) {
        F->counts[C_MAG_REJECTED] += 1;
    } else {
        F->counts[C_MAG_APPLIED] += 1;
        F->heading_found = 1;
        /* _correct_heading */
        double k = dt > 0.0 ? gain(F->mag_tau, dt, &F->mag_memo) : 1.0;
        if (F->mag.k_init != 0.0)
            k = PMAX(k, F->mag.k_init);
        F->P_head += k * (F->mag_floor - F->P_head);
        heading_bias(F, q6, dt, g_norm);
    }
    F->pending = 1;
    return 0;
}

/* t_at - s > mag_max_age * 1e9, compared exactly as Python compares an int with a float */
static int
older_than(long long d, double limit)
{
    if (!(limit < 9.2e18))
        return 0;
    return d > (long long)floor(limit);
}

static int
apply_mags(Filt *F, long long t_at)
{
    while (F->qhead < F->qpark && F->queue[F->qhead].s <= t_at) {
        const MagEntry *e = F->queue + F->qhead++;
        long long s = e->s;
        if (older_than(t_at - s, F->mag_max_age * 1e9)) {
            F->counts[C_MAG_STALE] += 1;
            F->mag_stamp = s;
            F->has_mag_stamp = 1;
            continue;
        }
        double dt = !F->has_mag_stamp ? 0.0 : (double)(s - F->mag_stamp) * 1e-9;
        F->mag_stamp = s;
        F->has_mag_stamp = 1;
        if (mag_step(F, s, e->m, dt) < 0)
            return -1;
    }
    return 0;
}

/* AttitudeFilter.add_mag's outcomes */
enum { MAG_QUEUED, MAG_IGNORED, MAG_INVALID, MAG_OUT_OF_ORDER };

/* AttitudeFilter.add_mag: one of MAG_*, or -1 with an exception set (no memory) */
static int
add_mag(Filt *F, long long s, const double *m)
{
    if (!F->use_mag)
        return MAG_IGNORED;
    double n2 = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
    if (!(1e-300 < n2 && n2 < INFINITY)) {
        F->counts[C_MAG_INVALID] += 1;
        return MAG_INVALID;
    }
    int has_last = F->qhead < F->qpark || F->has_mag_stamp;
    long long last = F->qhead < F->qpark ? F->queue[F->qpark - 1].s : F->mag_stamp;
    int current = !has_last || s > last;
    if (!current && (!older_than(last - s, F->mag_jump_ns)
                     || (F->qpark < F->qtail && s <= F->queue[F->qtail - 1].s))) {
        F->counts[C_MAG_OUT_OF_ORDER] += 1;
        return MAG_OUT_OF_ORDER;
    }
    if (queue_room(F) < 0)
        return -1;
    MagEntry e = {s, {m[0], m[1], m[2]}};
    if (current) {                      /* the current epoch goes on: before the parked ones */
        memmove(F->queue + F->qpark + 1, F->queue + F->qpark, (F->qtail - F->qpark) * sizeof(MagEntry));
        F->queue[F->qpark++] = e;
    } else {
        F->queue[F->qtail] = e;         /* parked: a new epoch (see AttitudeFilter.add_mag) */
    }
    F->qtail++;
    F->mag_received = 1;
    return MAG_QUEUED;
}

/* AttitudeFilter.update for one IMU sample (correction on, gate off): the status's code into
 * code_out; -1 with an exception set. The batch loop and FilterState.update both step this. */
static int
filter_update(Filt *F, long long stamp, const double *w, const double *a, int ok, long *code_out)
{
    long code_accepted = F->code_accepted, n_accepted = F->n_accepted, code_jump = F->code_jump;
    Base *it = F->it;
    /* Python composes q after each magnetometer step; when the IMU sample then goes on to the
     * final compose that is overwritten, so it is only done when the sample ends early, from
     * the integrator's attitude as it was then */
    double snap[4];
    F->pending = 0;
    if (F->qhead < F->qpark && it->has_stamp && apply_mags(F, it->stamp_ns) < 0)
        return -1;
    if (F->pending && fk_q_at_stamp(it, snap) < 0)
        return -1;
    if (F->online_bias && it->initialized)
        memcpy(it->bias, F->kf.b, sizeof(it->bias));
    long code = fk_update_values(it, stamp, w, a, ok, F->codes, code_accepted);
    if (code == -1 && PyErr_Occurred())
        return -1;
    *code_out = code;
    if (code < 0 || code >= n_accepted || (code != code_jump && !it->initialized)) {
        if (F->pending)
            compose_from(F, snap);
        return code >= 0 && code < n_accepted && F->use_mag ? remember(F, NULL) : 0;
    }
    if (code == code_jump && reset_filters(F, F->explicit_initial) < 0)
        return -1;
    if (!it->initialized)
        return F->use_mag ? remember(F, NULL) : 0;
    if (!F->aided_once) {
        memcpy(F->kf.b, it->bias, sizeof(F->kf.b));
        F->aided_once = 1;
        F->t_aided = stamp;
    }
    double dt = it->last_dt;
    rest_gyro(&F->rest, w, dt);
    int have = a != NULL && 0.0 < fabs(a[0]) + fabs(a[1]) + fabs(a[2])
               && fabs(a[0]) + fabs(a[1]) + fabs(a[2]) < INFINITY;
    if (have) {
        double q_g[4], f_g[3];
        rest_accel(&F->rest, a, dt);
        if (fk_q_at_stamp(it, q_g) < 0)
            return -1;
        fk_qrotate(q_g, a, f_g);
        feed(F, f_g, dt, q_g, F->rest.at_rest, F->rest.gyro_lp);
    } else {
        F->counts[C_ACCEL_MISSING] += 1;
        bias_update(&F->kf, dt, NULL, NULL, 0);
    }
    grow(F, dt);
    double qa[4];
    if (fk_q_at_stamp(it, qa) < 0 || (F->use_mag && remember(F, qa) < 0))
        return -1;
    if (F->qhead < F->qpark && apply_mags(F, stamp) < 0)
        return -1;
    /* AttitudeFilter._awaiting_heading */
    if (code == code_accepted && F->use_mag && !F->known && !F->heading_found
        && !older_than(stamp - F->t_aided, F->mag_max_age * 1e9)) {
        F->counts[C_AWAITING_HEADING] += 1;
        *code_out = F->code_wait;
    }
    compose_from(F, qa);        /* the integrator's attitude is as it was: fields change delta only */
    return 0;
}

static void
setup(Filt *F, const double *p)
{
    F->online_bias = p[P_ONLINE_BIAS] != 0.0;
    F->use_mag = p[P_USE_MAG] != 0.0;
    F->acc_tau = p[P_ACC_TAU];
    F->mag_tau = p[P_MAG_TAU];
    F->acc_floor = p[P_ACC_FLOOR];
    F->mag_floor = p[P_MAG_FLOOR];
    F->mag_max_age = p[P_MAG_MAX_AGE];
    F->mag_jump_ns = p[P_MAG_JUMP];
    F->mag_bias_tau = p[P_MAG_BIAS_TAU];
    F->p_incl0 = p[P_P_INCL0];
    F->p_head0 = p[P_P_HEAD0];
    Bias *k = &F->kf;
    k->sigma_init = p[P_B_SIGMA_INIT];
    k->forgetting_time = p[P_B_FORGET];
    k->clip = p[P_B_CLIP];
    k->sigma_motion = p[P_B_SIGMA_MOTION];
    k->vertical_factor = p[P_B_VERTICAL];
    k->sigma_rest = p[P_B_SIGMA_REST];
    k->sigma_forget = p[P_B_SIGMA_FORGET];
    Rest *r = &F->rest;
    lp_init(&r->lp_w, 3, p[P_R_TAU_W]);
    lp_init(&r->lp_f, 3, p[P_R_TAU_F]);
    r->gyro_threshold = p[P_R_GYRO];
    r->accel_threshold = p[P_R_ACCEL];
    r->min_duration = p[P_R_MIN];
    r->max_rate = p[P_R_MAX];
    Mag *g = &F->mag;
    g->tau = p[P_M_TAU];
    g->declination = p[P_M_DECL];
    g->current_tau = p[P_M_CUR_TAU];
    g->ref_tau = p[P_M_REF_TAU];
    g->norm_threshold = p[P_M_NORM];
    g->dip_threshold = p[P_M_DIP];
    g->new_time = p[P_M_NEW];
    g->new_first_time = p[P_M_NEW_FIRST];
    g->new_min_rate = p[P_M_NEW_RATE];
    g->min_undisturbed_time = p[P_M_MIN_UNDIST];
    g->max_rejection_time = p[P_M_MAX_REJ];
    g->rejection_factor = p[P_M_REJ_FACTOR];
    g->reject = p[P_M_REJECT] != 0.0;
    lp_init(&g->lp, 2, p[P_M_CUR_TAU]);
    lp_init(&F->acc_lp, 3, p[P_LP_ACC]);
    lp_init(&F->R_lp, 9, p[P_LP_R]);
    lp_init(&F->Rb_lp, 2, p[P_LP_RB]);
}

/* the status codes and flags of filter_update; -1 with an exception set */
static int
setup_codes(Filt *F, PyObject *codes, long n_accepted, long code_jump, long code_wait, int explicit_initial)
{
    F->code_accepted = fk_accepted_code(codes);
    if (F->code_accepted == -1 && PyErr_Occurred())
        return -1;
    F->codes = codes;
    F->n_accepted = n_accepted;
    F->code_jump = code_jump;
    F->code_wait = code_wait;
    F->explicit_initial = explicit_initial;
    return 0;
}

static void
filt_free(Filt *F)
{
    PyMem_Free(F->queue);
    F->queue = NULL;
    F->qhead = F->qpark = F->qtail = F->qcap = 0;
    hist_free(&F->hist);
}

/* AttitudeFilter._set_all after the integrator's set_attitude: the corrections restart from it */
static int
set_all(Filt *F)
{
    F->q_incl[0] = 1.0;
    F->q_incl[1] = F->q_incl[2] = F->q_incl[3] = 0.0;
    F->mag.delta = 0.0;
    F->mag.k_init = 0.0;
    lp_reset(&F->acc_lp);
    lp_reset(&F->R_lp);
    lp_reset(&F->Rb_lp);
    F->known = 1;
    F->hist.head = F->hist.n;
    return compose(F);
}

enum { A_IT, A_PARAMS, A_FLAGS, A_STAMPS, A_RATES, A_ACCEL, A_VALID, A_MS, A_MF, A_MB, A_Q, A_W, A_SD,
       A_CODE, A_CODES, N_ARGS };

PyObject *
fk_filter_batch(PyObject *mod, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != N_ARGS) {
        PyErr_SetString(PyExc_TypeError, "filter_batch(it, params, flags, stamps, rates, accel, valid, "
                        "mag_stamps, mag_fields, mag_before, q_out, w_out, sd_out, code_out, codes)");
        return NULL;
    }
    if (fk_base_type == NULL || !PyObject_TypeCheck(args[A_IT], (PyTypeObject *)fk_base_type)) {
        PyErr_SetString(PyExc_TypeError, "filter_batch: it must be an IntegratorBase");
        return NULL;
    }
    double p[N_PARAMS];
    int known, explicit_initial;
    long n_accepted, code_jump, code_wait;
    if (fk_doubles(args[A_PARAMS], p, N_PARAMS, "params must be a sequence of numbers",
                   "params: %zd numbers are needed") < 0
        || !PyArg_ParseTuple(args[A_FLAGS], "pplll", &known, &explicit_initial, &n_accepted, &code_jump,
                             &code_wait))
        return NULL;
    PyObject *codes = args[A_CODES];
    if (!PyDict_Check(codes)) {
        PyErr_SetString(PyExc_TypeError, "filter_batch: codes must be a dict");
        return NULL;
    }
    static const int writable[N_ARGS] = {[A_Q] = 1, [A_W] = 1, [A_SD] = 1, [A_CODE] = 1};
    Py_buffer v[N_ARGS];
    memset(v, 0, sizeof(v));
    PyObject *res = NULL;
    Filt F;
    memset(&F, 0, sizeof(F));
    for (int i = A_STAMPS; i <= A_CODE; i++) {
        if (args[i] == Py_None && (i == A_ACCEL || i == A_VALID))
            continue;
        int fl = PyBUF_C_CONTIGUOUS | (writable[i] ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(args[i], &v[i], fl) < 0)
            goto done;
    }
    Py_ssize_t n = v[A_STAMPS].len / 8, nm = v[A_MS].len / 8;
    int have_a = v[A_ACCEL].obj != NULL, have_v = v[A_VALID].obj != NULL;
    if (v[A_STAMPS].len != n * 8 || v[A_RATES].len != n * 24 || (have_a && v[A_ACCEL].len != n * 24)
        || (have_v && v[A_VALID].len != n) || v[A_MS].len != nm * 8 || v[A_MF].len != nm * 24 || v[A_MB].len != nm * 8
        || v[A_Q].len != n * 32 || v[A_W].len != n * 24 || v[A_SD].len != n * 16 || v[A_CODE].len != n) {
        PyErr_SetString(PyExc_ValueError, "filter_batch: need stamps (N,) int64, rates (N, 3), accel (N, 3) "
                        "or None, valid (N,) uint8 or None, mag_stamps (M,) int64, mag_fields (M, 3), mag_before (M,) "
                        "int64, q_out "
                        "(N, 4), w_out (N, 3), sd_out (N, 2), code_out (N,) int8");
        goto done;
    }
    F.it = (Base *)args[A_IT];
    if (setup_codes(&F, codes, n_accepted, code_jump, code_wait, explicit_initial) < 0)
        goto done;
    setup(&F, p);
    if (reset_filters(&F, known) < 0)
        goto done;
    const long long *st = v[A_STAMPS].buf, *ms = v[A_MS].buf, *mb = v[A_MB].buf;
    const double *rt = v[A_RATES].buf, *ac = have_a ? v[A_ACCEL].buf : NULL, *mf = v[A_MF].buf;
    const unsigned char *ok = have_v ? v[A_VALID].buf : NULL;
    double *qo = v[A_Q].buf, *wo = v[A_W].buf, *so = v[A_SD].buf;
    signed char *co = v[A_CODE].buf;
    Py_ssize_t j = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        for (; j < nm && mb[j] <= i; j++)      /* the fields that arrived before IMU sample i */
            if (add_mag(&F, ms[j], mf + 3 * j) < 0)
                goto done;
        long code;
        if (filter_update(&F, st[i], rt + 3 * i, ac ? ac + 3 * i : NULL, ok == NULL || ok[i], &code) < 0)
            goto done;
        co[i] = (signed char)code;
        memcpy(qo + 4 * i, F.q, sizeof(F.q));
        if (fk_last_rate(F.it, wo + 3 * i) < 0)
            goto done;
        so[2 * i] = sqrt(F.P_incl);
        so[2 * i + 1] = sqrt(F.P_head);
    }
    res = Py_BuildValue("(LLLLLLLLL)", F.counts[0], F.counts[1], F.counts[2], F.counts[3], F.counts[4],
                        F.counts[5], F.counts[6], F.counts[7], F.counts[8]);
done:
    filt_free(&F);
    for (int i = 0; i < N_ARGS; i++)
        if (v[i].obj)
            PyBuffer_Release(&v[i]);
    return res;
}

/* ------------------------------------------------------------- FilterState ---- */

/* The filter's state between samples, for AttitudeFilter's per-sample path: update and add_mag
 * step the same filter_update and add_mag as filter_batch's loop. The integrator stays the
 * Python object (its state is read and stepped through _integrator.h); the filter's counters
 * are added to its counts dict after every call, so the dict is always current. */
typedef struct {
    PyObject_HEAD
    Filt F;
    PyObject *it, *codes, *statuses, *names, *counts;
    long long synced[N_COUNTS];
} FState;

static PyObject *s_queued, *s_ignored, *s_mag_invalid, *s_mag_out_of_order;

static int
sync_counts(FState *self)
{
    for (int i = 0; i < N_COUNTS; i++) {
        long long d = self->F.counts[i] - self->synced[i];
        if (d == 0)
            continue;
        PyObject *key = PyTuple_GET_ITEM(self->names, i);
        PyObject *old = PyDict_GetItemWithError(self->counts, key);
        if (old == NULL && PyErr_Occurred())
            return -1;
        PyObject *dv = PyLong_FromLongLong(d);
        PyObject *nv = dv == NULL ? NULL : old == NULL ? (Py_INCREF(dv), dv) : PyNumber_Add(old, dv);
        Py_XDECREF(dv);
        if (nv == NULL)
            return -1;
        int r = PyDict_SetItem(self->counts, key, nv);
        Py_DECREF(nv);
        if (r < 0)
            return -1;
        self->synced[i] = self->F.counts[i];
    }
    return 0;
}

/* a stamp as AttitudeIntegrator.update takes it (int(), then 64 bits); -1 with an exception set */
static int
stamp_arg(PyObject *o, long long *out)
{
    PyObject *i = PyLong_CheckExact(o) ? (Py_INCREF(o), o) : PyNumber_Long(o);
    if (i == NULL)
        return -1;
    *out = PyLong_AsLongLong(i);
    Py_DECREF(i);
    return *out == -1 && PyErr_Occurred() ? -1 : 0;
}

/* three numbers (float() of each, as the Python step reads them); -1 with an exception set */
static int
vec3_arg(PyObject *o, double *out, const char *what)
{
    if (PyTuple_CheckExact(o) && PyTuple_GET_SIZE(o) == 3) {
        for (int i = 0; i < 3; i++) {
            PyObject *v = PyTuple_GET_ITEM(o, i);
            out[i] = PyFloat_CheckExact(v) ? PyFloat_AS_DOUBLE(v) : PyFloat_AsDouble(v);
            if (out[i] == -1.0 && PyErr_Occurred())
                return -1;
        }
        return 0;
    }
    return fk_doubles(o, out, 3, what, what);
}

static PyObject *
FState_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
    PyObject *it, *params, *flags, *codes, *statuses, *names, *counts;
    if (kw != NULL && PyDict_GET_SIZE(kw)) {
        PyErr_SetString(PyExc_TypeError, "FilterState takes no keyword arguments");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "OOO!O!O!O!O!:FilterState", &it, &params, &PyTuple_Type, &flags,
                          &PyDict_Type, &codes, &PyTuple_Type, &statuses, &PyTuple_Type, &names,
                          &PyDict_Type, &counts))
        return NULL;
    if (fk_base_type == NULL || !PyObject_TypeCheck(it, (PyTypeObject *)fk_base_type)) {
        PyErr_SetString(PyExc_TypeError, "FilterState: it must be an IntegratorBase");
        return NULL;
    }
    if (PyTuple_GET_SIZE(names) != N_COUNTS) {
        PyErr_Format(PyExc_ValueError, "FilterState: %d count names are needed", N_COUNTS);
        return NULL;
    }
    double p[N_PARAMS];
    int known, explicit_initial;
    long n_accepted, code_jump, code_wait;
    if (fk_doubles(params, p, N_PARAMS, "params must be a sequence of numbers",
                   "params: %zd numbers are needed") < 0
        || !PyArg_ParseTuple(flags, "pplll", &known, &explicit_initial, &n_accepted, &code_jump, &code_wait))
        return NULL;
    if (n_accepted < 0 || n_accepted > PyTuple_GET_SIZE(statuses) || code_wait < 0
        || code_wait >= PyTuple_GET_SIZE(statuses)) {
        PyErr_SetString(PyExc_ValueError, "FilterState: the status codes must index statuses");
        return NULL;
    }
    FState *self = (FState *)type->tp_alloc(type, 0);
    if (self == NULL)
        return NULL;
    PyObject *keep[5] = {it, codes, statuses, names, counts};
    for (int i = 0; i < 5; i++)
        Py_INCREF(keep[i]);
    self->it = it;
    self->codes = codes;
    self->statuses = statuses;
    self->names = names;
    self->counts = counts;
    Filt *F = &self->F;
    F->it = (Base *)it;
    if (setup_codes(F, codes, n_accepted, code_jump, code_wait, explicit_initial) < 0) {
        Py_DECREF(self);
        return NULL;
    }
    setup(F, p);
    if (reset_filters(F, known) < 0) {
        Py_DECREF(self);
        return NULL;
    }
    return (PyObject *)self;
}

static int
FState_traverse(FState *self, visitproc visit, void *arg)
{
    Py_VISIT(self->it);
    Py_VISIT(self->codes);
    Py_VISIT(self->statuses);
    Py_VISIT(self->names);
    Py_VISIT(self->counts);
    Py_VISIT(Py_TYPE(self));
    return 0;
}

static int
FState_clear(FState *self)
{
    self->F.it = NULL;
    self->F.codes = NULL;
    Py_CLEAR(self->it);
    Py_CLEAR(self->codes);
    Py_CLEAR(self->statuses);
    Py_CLEAR(self->names);
    Py_CLEAR(self->counts);
    return 0;
}

static void
FState_dealloc(FState *self)
{
    PyTypeObject *tp = Py_TYPE(self);
    PyObject_GC_UnTrack(self);
    FState_clear(self);
    filt_free(&self->F);
    tp->tp_free((PyObject *)self);
    Py_DECREF(tp);
}

static int
alive(FState *self)
{
    if (self->it != NULL)
        return 0;
    PyErr_SetString(PyExc_RuntimeError, "FilterState: cleared");
    return -1;
}

/* update(stamp_ns, rate, accel=None, rates_valid=True): AttitudeFilter.update */
static PyObject *
FState_update(FState *self, PyObject *const *args, size_t nargsf, PyObject *kwnames)
{
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
    PyObject *a[4] = {NULL, NULL, Py_None, Py_True};
    static const char *const kws[4] = {"stamp_ns", "rate", "accel", "rates_valid"};
    if (nargs > 4) {
        PyErr_SetString(PyExc_TypeError, "update() takes at most 4 arguments");
        return NULL;
    }
    for (Py_ssize_t i = 0; i < nargs; i++)
        a[i] = args[i];
    Py_ssize_t nk = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    for (Py_ssize_t i = 0; i < nk; i++) {
        const char *k = PyUnicode_AsUTF8(PyTuple_GET_ITEM(kwnames, i));
        int j = 0;
        while (k != NULL && j < 4 && strcmp(k, kws[j]) != 0)
            j++;
        if (k == NULL || j == 4 || j < nargs) {
            if (k != NULL)
                PyErr_Format(PyExc_TypeError, "update() got an unexpected or repeated argument '%s'", k);
            return NULL;
        }
        a[j] = args[nargs + i];
    }
    if (a[0] == NULL || a[1] == NULL) {
        PyErr_SetString(PyExc_TypeError, "update() needs stamp_ns and rate");
        return NULL;
    }
    if (alive(self) < 0)
        return NULL;
    long long stamp;
    double w[3], acc[3];
    int ok = PyObject_IsTrue(a[3]);
    if (ok < 0 || stamp_arg(a[0], &stamp) < 0)
        return NULL;
    if (vec3_arg(a[1], w, "rate must be 3 numbers") < 0) {
        if (ok)
            return NULL;
        PyErr_Clear();                  /* no rates in this message: never read (no_rates) */
        w[0] = w[1] = w[2] = NAN;
    }
    if (a[2] != Py_None && vec3_arg(a[2], acc, "accel must be None or 3 numbers") < 0)
        return NULL;
    long code;
    int r = filter_update(&self->F, stamp, w, a[2] != Py_None ? acc : NULL, ok, &code);
    if (sync_counts(self) < 0 || r < 0)
        return NULL;
    if (code < 0 || code >= PyTuple_GET_SIZE(self->statuses)) {
        PyErr_Format(PyExc_ValueError, "FilterState: status code %ld has no name", code);
        return NULL;
    }
    PyObject *st = PyTuple_GET_ITEM(self->statuses, code);
    Py_INCREF(st);
    return st;
}

/* add_mag(stamp_ns, field): AttitudeFilter.add_mag */
static PyObject *
FState_add_mag(FState *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "add_mag(stamp_ns, field)");
        return NULL;
    }
    if (alive(self) < 0)
        return NULL;
    if (!self->F.use_mag) {
        Py_INCREF(s_ignored);
        return s_ignored;
    }
    long long stamp;
    double m[3];
    if (vec3_arg(args[1], m, "field must be 3 numbers") < 0 || stamp_arg(args[0], &stamp) < 0)
        return NULL;
    int r = add_mag(&self->F, stamp, m);
    if (sync_counts(self) < 0 || r < 0)
        return NULL;
    PyObject *st = r == MAG_QUEUED ? s_queued : r == MAG_INVALID ? s_mag_invalid : r == MAG_IGNORED ? s_ignored
                   : s_mag_out_of_order;
    Py_INCREF(st);
    return st;
}

/* reset(known): AttitudeFilter._reset_filters, after the integrator's reset */
static PyObject *
FState_reset(FState *self, PyObject *known)
{
    int k = PyObject_IsTrue(known);
    if (k < 0 || alive(self) < 0 || reset_filters(&self->F, k) < 0)
        return NULL;
    Py_RETURN_NONE;
}

/* set_all(): AttitudeFilter._set_all, after the integrator's set_attitude */
static PyObject *
FState_set_all(FState *self, PyObject *unused)
{
    if (alive(self) < 0 || set_all(&self->F) < 0)
        return NULL;
    Py_RETURN_NONE;
}

/* fresh(): the parts AttitudeFilter._build makes anew (bias, rest, heading) as constructed */
static PyObject *
FState_fresh(FState *self, PyObject *unused)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    bias_reset(&self->F.kf, zero);
    rest_reset(&self->F.rest);
    mag_reset(&self->F.mag, 0.0, 0);
    Py_RETURN_NONE;
}

static PyObject *
entries(const MagEntry *e, Py_ssize_t n)
{
    PyObject *l = PyList_New(n);
    for (Py_ssize_t i = 0; l != NULL && i < n; i++) {
        PyObject *t = Py_BuildValue("(L(ddd))", e[i].s, e[i].m[0], e[i].m[1], e[i].m[2]);
        if (t == NULL)
            Py_CLEAR(l);
        else
            PyList_SET_ITEM(l, i, t);
    }
    return l;
}

static PyObject *
opt_stamp(int has, long long s)
{
    if (!has)
        Py_RETURN_NONE;
    return PyLong_FromLongLong(s);
}

/* carried(): what AttitudeFilter.reconfigure keeps over a rebuild (see set_carried) */
static PyObject *
FState_carried(FState *self, PyObject *unused)
{
    Filt *F = &self->F;
    PyObject *q = entries(F->queue + F->qhead, F->qpark - F->qhead);
    PyObject *pk = entries(F->queue + F->qpark, F->qtail - F->qpark);
    PyObject *ms = opt_stamp(F->has_mag_stamp, F->mag_stamp), *ta = opt_stamp(F->aided_once, F->t_aided);
    PyObject *r = NULL;
    if (q && pk && ms && ta)
        r = Py_BuildValue("(OOOOOOOdd)", q, pk, ms, F->mag_received ? Py_True : Py_False,
                          F->aided_once ? Py_True : Py_False, ta, F->heading_found ? Py_True : Py_False,
                          F->P_incl, F->P_head);
    Py_XDECREF(q);
    Py_XDECREF(pk);
    Py_XDECREF(ms);
    Py_XDECREF(ta);
    return r;
}

/* set_carried((queue, parked, mag_stamp, mag_received, aided_once, t_aided, heading_found,
 * P_incl, P_head)), the queues as sequences of (stamp, (mx, my, mz)) */
static PyObject *
FState_set_carried(FState *self, PyObject *t)
{
    PyObject *q, *pk, *ms, *ta;
    int rx, ao, hf;
    double pi, ph;
    if (!PyArg_ParseTuple(t, "OOOppOpdd", &q, &pk, &ms, &rx, &ao, &ta, &hf, &pi, &ph))
        return NULL;
    Filt *F = &self->F;
    long long mstamp = 0, tstamp = 0;
    if ((ms != Py_None && stamp_arg(ms, &mstamp) < 0) || (ta != Py_None && stamp_arg(ta, &tstamp) < 0))
        return NULL;
    F->qhead = F->qpark = F->qtail = 0;
    PyObject *lists[2] = {q, pk};
    for (int k = 0; k < 2; k++) {
        PyObject *f = PySequence_Fast(lists[k], "the queues must be sequences");
        if (f == NULL)
            return NULL;
        for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(f); i++) {
            PyObject *e = PySequence_Fast_GET_ITEM(f, i), *so, *mo;
            MagEntry m;
            if (!PyArg_ParseTuple(e, "OO", &so, &mo) || stamp_arg(so, &m.s) < 0
                || vec3_arg(mo, m.m, "a field must be 3 numbers") < 0 || queue_room(F) < 0) {
                Py_DECREF(f);
                return NULL;
            }
            F->queue[F->qtail++] = m;
        }
        Py_DECREF(f);
        if (k == 0)
            F->qpark = F->qtail;
    }
    F->has_mag_stamp = ms != Py_None;
    F->mag_stamp = mstamp;
    F->mag_received = rx;
    F->aided_once = ao;
    F->t_aided = tstamp;
    F->heading_found = hf;
    F->P_incl = pi;
    F->P_head = ph;
    Py_RETURN_NONE;
}

static PyObject *
get_q(FState *self, void *c)
{
    const double *q = self->F.q;
    return Py_BuildValue("(dddd)", q[0], q[1], q[2], q[3]);
}

static PyObject *
get_bias(FState *self, void *c)
{
    const double *b = self->F.kf.b;
    return Py_BuildValue("(ddd)", b[0], b[1], b[2]);
}

static PyObject *
get_double(FState *self, void *c)
{
    const char *k = c;
    const Filt *F = &self->F;
    return PyFloat_FromDouble(k[0] == 'i' ? sqrt(F->P_incl) : k[0] == 'h' ? sqrt(F->P_head) : F->mag.delta);
}

static PyObject *
get_flag(FState *self, void *c)
{
    const char *k = c;
    const Filt *F = &self->F;
    return PyBool_FromLong(k[0] == 'k' ? F->known : k[0] == 'h' ? F->heading_found : F->mag_received);
}

static PyGetSetDef FState_getset[] = {
    {"q", (getter)get_q, NULL, "q_frd_ned after the last step (w, x, y, z)", NULL},
    {"bias", (getter)get_bias, NULL, "the online bias estimate (rad/s, frd)", NULL},
    {"inclination_stddev", (getter)get_double, NULL, "1-sigma of roll/pitch (rad)", "i"},
    {"heading_stddev", (getter)get_double, NULL, "1-sigma of the heading (rad)", "h"},
    {"delta", (getter)get_double, NULL, "the heading offset (rad, about down)", "d"},
    {"known", (getter)get_flag, NULL, "the start was set, not found from the data", "k"},
    {"heading_found", (getter)get_flag, NULL, "a field has been used since the start", "h"},
    {"mag_received", (getter)get_flag, NULL, "a field was queued since the start", "m"},
    {NULL}
};

static PyMemberDef FState_members[] = {
    {"mag_jump_ns", T_DOUBLE, offsetof(FState, F.mag_jump_ns), 0, "time_jump_threshold (ns) for the fields"},
    {NULL}
};

static PyMethodDef FState_methods[] = {
    {"update", (PyCFunction)(void (*)(void))FState_update, METH_FASTCALL | METH_KEYWORDS,
     "update(stamp_ns, rate, accel=None, rates_valid=True) -> status: AttitudeFilter.update"},
    {"add_mag", (PyCFunction)(void (*)(void))FState_add_mag, METH_FASTCALL,
     "add_mag(stamp_ns, field) -> 'queued' or why not: AttitudeFilter.add_mag"},
    {"reset", (PyCFunction)FState_reset, METH_O, "reset(known): the filters' start"},
    {"set_all", (PyCFunction)FState_set_all, METH_NOARGS, "set_all(): restart at the integrator's attitude"},
    {"fresh", (PyCFunction)FState_fresh, METH_NOARGS, "fresh(): bias, rest and heading as constructed"},
    {"carried", (PyCFunction)FState_carried, METH_NOARGS, "carried() -> the state a rebuild keeps"},
    {"set_carried", (PyCFunction)FState_set_carried, METH_O, "set_carried(t): see carried()"},
    {NULL}
};

static PyType_Slot FState_slots[] = {
    {Py_tp_new, FState_new},
    {Py_tp_dealloc, FState_dealloc},
    {Py_tp_traverse, FState_traverse},
    {Py_tp_clear, FState_clear},
    {Py_tp_getset, FState_getset},
    {Py_tp_members, FState_members},
    {Py_tp_methods, FState_methods},
    {Py_tp_doc, "FilterState(it, params, flags, codes, statuses, count_names, counts): the compiled "
                "per-sample step of aiding.AttitudeFilter (the one filter_batch loops over)."},
    {0, NULL}
};

PyType_Spec fk_filter_spec = {
    "frames_kin.core._kernels.FilterState", sizeof(FState), 0, Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    FState_slots
};

int
fk_filter_init(void)
{
#define INTERN(var, text) if ((var = PyUnicode_InternFromString(text)) == NULL) return -1
    INTERN(s_queued, "queued");
    INTERN(s_ignored, "ignored");
    INTERN(s_mag_invalid, "mag_invalid");
    INTERN(s_mag_out_of_order, "mag_out_of_order");
#undef INTERN
    return 0;
}

PyObject *
fk_filter_param_names(void)
{
#define P_NAME(id, name) name,
    static const char *const names[N_PARAMS] = {FILTER_PARAMS(P_NAME)};
#undef P_NAME
    PyObject *t = PyTuple_New(N_PARAMS);
    for (int i = 0; t != NULL && i < N_PARAMS; i++) {
        PyObject *u = PyUnicode_InternFromString(names[i]);
        if (u == NULL)
            Py_CLEAR(t);
        else
            PyTuple_SET_ITEM(t, i, u);
    }
    return t;
}
