/* TOPP-RA's two passes (Pham and Pham 2018) for joint velocity and acceleration limits, as toppra's
 * TOPPRA runs them with JointVelocityConstraint and JointAccelerationConstraint (interpolation
 * discretization) and its time-optimal forward step, in C: toppra's own passes loop over the grid
 * in Python, solving a small LP per grid point (~5 ms a path of 300 points).
 *
 * Along a path q(s) on a grid s_0 .. s_N, x = s'^2 and u = s'' (constant on each interval, so
 * x_{i+1} = x_i + 2 d_i u_i). At grid point i: x <= xmax_i from the velocity limits, and for each
 * joint |q'_i u + q''_i x| <= a (at s_i) and |q'_{i+1} u + q''_{i+1} (x + 2 d_i u)| <= a (at s_{i+1}:
 * the interpolation scheme). The backward pass computes the controllable sets K_i (the x from
 * which the path can still end at rest), the forward pass takes the largest u from x_0 = 0 that
 * stays within K_{i+1}. Each stage's LP has two variables: every constraint is alpha u + beta x <=
 * gamma, so the feasible x are those where the largest lower bound on u is at most the smallest
 * upper bound, an intersection of one half-line per (lower, upper) pair: exact, no iteration.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* the version of this file's interface that its Python bindings (ABI_VERSION in reachability.py)
 * are written for: change both together; the loader checks it after dlopen */
#define MF_ABI_VERSION 1

int mf_abi_version(void) { return MF_ABI_VERSION; }

/* no structs are mirrored in Python */
int mf_struct_sizes(int64_t *out, int n)
{
    (void)out, (void)n;
    return 0;
}

/* below this, a constraint's coefficient of u is taken as 0 (the constraint bounds x alone) */
#define FLAT 1e-12
/* x (s'^2) and u tolerated past a bound by rounding */
#define SLACK 1e-9

typedef struct {
    int n;
    double alpha[256], beta[256], gamma[256]; /* alpha u + beta x <= gamma */
} Stage;

static void add(Stage *st, double alpha, double beta, double gamma)
{
    st->alpha[st->n] = alpha, st->beta[st->n] = beta, st->gamma[st->n] = gamma;
    ++st->n;
}

/* The constraints of stage i (between grid points i and i + 1), the controllable set of i + 1
 * [lo, hi] among them. */
static void stage(Stage *st, int dof, const double *qd, const double *qdd, double d, const double *amax, double lo,
                  double hi)
{
    st->n = 0;
    const double *qd1 = qd + dof, *qdd1 = qdd + dof;
    for (int j = 0; j < dof; ++j) {
        add(st, qd[j], qdd[j], amax[j]); /* at s_i */
        add(st, -qd[j], -qdd[j], amax[j]);
        double a1 = qd1[j] + 2.0 * d * qdd1[j]; /* at s_{i+1}, x_{i+1} = x + 2 d u */
        add(st, a1, qdd1[j], amax[j]);
        add(st, -a1, -qdd1[j], amax[j]);
    }
    add(st, 2.0 * d, 1.0, hi); /* x + 2 d u within [lo, hi] */
    add(st, -2.0 * d, -1.0, -lo);
}

/* The x in [xlo, xhi] for which some u meets every constraint of st, into *lo, *hi; 0 when none. */
static int feasible_x(const Stage *st, double xlo, double xhi, double *lo, double *hi)
{
    /* bounds on u as lines p + q x: upper from alpha > 0, lower from alpha < 0 */
    double up_p[256], up_q[256], lo_p[256], lo_q[256];
    int nu = 0, nl = 0;
    for (int k = 0; k < st->n; ++k) {
        double a = st->alpha[k], b = st->beta[k], g = st->gamma[k];
        if (fabs(a) <= FLAT) { /* b x <= g */
            if (b > FLAT)
                xhi = fmin(xhi, g / b);
            else if (b < -FLAT)
                xlo = fmax(xlo, g / b);
            else if (g < -SLACK)
                return 0;
            continue;
        }
        if (a > 0.0)
            up_p[nu] = g / a, up_q[nu++] = -b / a;
        else
            lo_p[nl] = g / a, lo_q[nl++] = -b / a;
    }
    for (int l = 0; l < nl; ++l)
        for (int r = 0; r < nu; ++r) { /* lo_p + lo_q x <= up_p + up_q x */
            double c = lo_q[l] - up_q[r], e = up_p[r] - lo_p[l];
            if (c > FLAT)
                xhi = fmin(xhi, e / c);
            else if (c < -FLAT)
                xlo = fmax(xlo, e / c);
            else if (e < -SLACK)
                return 0;
        }
    *lo = xlo, *hi = xhi;
    return xlo <= xhi + SLACK;
}

/* The u that meet every constraint of st at x, into *lo, *hi; 0 when none. */
static int feasible_u(const Stage *st, double x, double *lo, double *hi)
{
    double ulo = -INFINITY, uhi = INFINITY;
    for (int k = 0; k < st->n; ++k) {
        double a = st->alpha[k], room = st->gamma[k] - st->beta[k] * x;
        if (fabs(a) <= FLAT) {
            if (room < -SLACK * fmax(1.0, fabs(st->gamma[k])))
                return 0;
            continue;
        }
        if (a > 0.0)
            uhi = fmin(uhi, room / a);
        else
            ulo = fmax(ulo, room / a);
    }
    *lo = ulo, *hi = uhi;
    return ulo <= uhi + SLACK;
}

/* Path velocities s' at the n + 1 grid points (into sd) of the time-optimal motion from rest to
 * rest: qd, qdd (n + 1) x dof the path's first and second derivatives at the grid points, d (n)
 * the grid's intervals, vmax and amax (dof) the limits. Returns 0, or 1 when the path cannot be
 * timed within the limits (a controllable set is empty), or -1 (more than 60 joints, or no
 * memory). */
int mf_path_velocities(int n, int dof, const double *qd, const double *qdd, const double *d, const double *vmax,
                       const double *amax, double *sd)
{
    if (n < 1 || dof < 1 || dof > 60)
        return -1;
    double *klo = malloc(sizeof(double) * (n + 1)), *khi = malloc(sizeof(double) * (n + 1));
    Stage *st = malloc(sizeof *st);
    int result = 0;
    if (!klo || !khi || !st) {
        result = -1;
        goto done;
    }
    /* the velocity limits: x <= xmax at each grid point */
    for (int i = 0; i <= n; ++i) {
        double xmax = INFINITY;
        for (int j = 0; j < dof; ++j) {
            double v = fabs(qd[(long)i * dof + j]);
            if (v > FLAT)
                xmax = fmin(xmax, (vmax[j] / v) * (vmax[j] / v));
        }
        khi[i] = xmax; /* until the backward pass narrows it */
    }
    klo[n] = 0.0, khi[n] = 0.0; /* at rest at the end */
    for (int i = n - 1; i >= 0; --i) {
        stage(st, dof, qd + (long)i * dof, qdd + (long)i * dof, d[i], amax, klo[i + 1], khi[i + 1]);
        if (!feasible_x(st, 0.0, khi[i], &klo[i], &khi[i])) {
            result = 1;
            goto done;
        }
        klo[i] = fmax(klo[i], 0.0);
    }
    if (klo[0] > SLACK) { /* rest at the start is not controllable */
        result = 1;
        goto done;
    }
    double x = 0.0;
    sd[0] = 0.0;
    for (int i = 0; i < n; ++i) {
        stage(st, dof, qd + (long)i * dof, qdd + (long)i * dof, d[i], amax, klo[i + 1], khi[i + 1]);
        double ulo, uhi;
        if (!feasible_u(st, x, &ulo, &uhi)) {
            result = 1;
            goto done;
        }
        double next = x + 2.0 * d[i] * fmax(ulo, uhi);
        next = fmin(fmax(next, klo[i + 1]), khi[i + 1]); /* rounding only: the LP kept it inside */
        x = fmax(next, 0.0);
        sd[i + 1] = sqrt(x);
    }
done:
    free(klo), free(khi), free(st);
    return result;
}
