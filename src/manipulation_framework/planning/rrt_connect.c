/* RRT-Connect (Kuffner and LaValle 2000) in joint space, as OMPL's geometric::RRTConnect runs it
 * but for which tree grows (`balance`, below) and which samples it takes (dynamic domains, below):
 * a tree from the start and one from the goals grow towards uniform samples, at most `range`
 * (Euclidean, each joint weighted) per edge, and after every extension the other tree is pulled
 * towards the new state edge by edge until it reaches it (a path) or is blocked. Nearest
 * neighbours are a linear scan (trees of a few thousand states). Edges are checked by a function
 * the caller passes (the collision kernel's whole-edge check), start tree edges from parent to
 * child, goal tree edges from child to parent, as OMPL does. Searches racing in threads share a
 * stop flag: the first to find a path raises it, and the others end at their next iteration. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* the version of this file's interface (structs, functions) that its Python bindings (ABI_VERSION in
 * compiled_planners.py) are written for: change both together; the loader checks it after dlopen */
#define MF_ABI_VERSION 5

int mf_abi_version(void) { return MF_ABI_VERSION; }

/* 1 when the edge a -> b is free, 0 when not, < 0 on an error */
typedef int (*MotionFn)(void *context, const double *a, const double *b);

typedef struct {
    int32_t dof;
    const double *lower, *upper; /* dof: the sampling box */
    const double *weight;        /* dof: of each joint's change in the distance (prismatic: rad per m) */
    double range;                /* longest edge (weighted Euclidean, rad) */
    double budget;               /* s */
    uint64_t seed;
    int32_t max_states; /* per tree */
    /* 1: the smaller tree grows next (Kuffner and LaValle's balanced variant): a tree boxed in
     * (a goal in a cage) keeps trying instead of waiting while the other fills free space;
     * 0: the trees take turns, as OMPL's */
    int32_t balance;
    int32_t *stop;      /* NULL, or a flag shared by racing searches: each ends once it is set, and
                         * sets it when it finds a path */
    /* dynamic domains (Yershova et al. 2005, with Jaillet et al.'s adaptive radius): a state whose
     * extension was trapped takes samples only within its radius (first `dd_radius`, then shrunk by
     * `dd_alpha` on each trap down to `dd_min_radius`, grown by it on each success); <= 0: off */
    double dd_radius, dd_alpha, dd_min_radius;
} Config;

/* the sizes of the structs the bindings mirror, in the order of STRUCTS in compiled_planners.py:
 * writes at most n, returns how many there are */
int mf_struct_sizes(int64_t *out, int n) {
    const int64_t sizes[] = {(int64_t)sizeof(Config)};
    const int count = (int)(sizeof sizes / sizeof sizes[0]);
    for (int i = 0; i < n && i < count; ++i) out[i] = sizes[i];
    return count;
}

typedef struct {
    int dof, size, capacity;
    double *q;       /* size x dof */
    int32_t *parent; /* -1 at a root */
    double *radius;  /* the dynamic domain of each state (INFINITY: not trapped yet) */
} Tree;

static int tree_add(Tree *t, const double *q, int parent)
{
    if (t->size == t->capacity) {
        int capacity = t->capacity ? 2 * t->capacity : 1024;
        double *nq = realloc(t->q, sizeof(double) * t->dof * capacity);
        if (nq)
            t->q = nq;
        int32_t *np_ = realloc(t->parent, sizeof(int32_t) * capacity);
        if (np_)
            t->parent = np_;
        double *nr = realloc(t->radius, sizeof(double) * capacity);
        if (nr)
            t->radius = nr;
        if (!nq || !np_ || !nr)
            return -1;
        t->capacity = capacity;
    }
    memcpy(t->q + (long)t->dof * t->size, q, sizeof(double) * t->dof);
    t->parent[t->size] = parent;
    t->radius[t->size] = INFINITY;
    return t->size++;
}

/* The squared weighted distance of a and b, stopped once it reaches `stop`. */
static inline double distance2(int dof, const double *w, const double *a, const double *b, double stop)
{
    double d = 0.0;
    for (int k = 0; k < dof && d < stop; ++k) {
        double x = w[k] * (a[k] - b[k]);
        d += x * x;
    }
    return d;
}

static int nearest(const Tree *t, const double *w, const double *q)
{
    int best = 0;
    double best_d = INFINITY;
    for (int i = 0; i < t->size; ++i) {
        double d = distance2(t->dof, w, t->q + (long)t->dof * i, q, best_d);
        if (d < best_d)
            best_d = d, best = i;
    }
    return best;
}

/* splitmix64: a small, fast, well-mixed generator */
static uint64_t next_random(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

enum { TRAPPED, ADVANCED, REACHED, FAILED, REJECTED };

/* One extension of `t` towards `target`: at most range long; the new state's index in *added.
 * With `dd` (a sample, dynamic domains on), a target beyond the nearest state's domain is
 * REJECTED unchecked, and the domain follows the outcome. */
static int grow(Tree *t, int is_start, const double *target, const double *w, double range, MotionFn motion,
                void *context, int *added, const Config *dd)
{
    int dof = t->dof, near = nearest(t, w, target);
    const double *from = t->q + (long)dof * near;
    double q[64], d = sqrt(distance2(dof, w, target, from, INFINITY));
    double *radius = t->radius + near;
    if (dd && d > *radius)
        return REJECTED;
    int reach = d <= range;
    for (int k = 0; k < dof; ++k)
        q[k] = reach ? target[k] : from[k] + (target[k] - from[k]) * (range / d);
    int free = is_start ? motion(context, from, q) : motion(context, q, from);
    if (free < 0)
        return FAILED;
    if (dd && !free)
        *radius = isinf(*radius) ? dd->dd_radius : fmax(*radius * (1.0 - dd->dd_alpha), dd->dd_min_radius);
    else if (dd && !isinf(*radius))
        *radius *= 1.0 + dd->dd_alpha;
    if (!free)
        return TRAPPED;
    if ((*added = tree_add(t, q, near)) < 0)
        return FAILED;
    return reach ? REACHED : ADVANCED;
}

/* The states root(start) -> ... -> a == b -> ... -> root(goal), into a new array *path (n
 * states; -1 without memory). */
static int write_path(const Tree *start, int a, const Tree *goal, int b, double **path)
{
    int dof = start->dof, to_a = 0, n;
    for (int i = a; i >= 0; i = start->parent[i])
        ++to_a;
    n = to_a;
    for (int i = goal->parent[b]; i >= 0; i = goal->parent[i])
        ++n;
    double *out = malloc(sizeof(double) * dof * n);
    if (!out)
        return -1;
    int k = to_a;
    for (int i = a; i >= 0; i = start->parent[i])
        memcpy(out + (long)dof * --k, start->q + (long)dof * i, sizeof(double) * dof);
    k = to_a;
    for (int i = goal->parent[b]; i >= 0; i = goal->parent[i])
        memcpy(out + (long)dof * k++, goal->q + (long)dof * i, sizeof(double) * dof);
    *path = out;
    return n;
}

/* Searches a path from `start` to any of the n_goals goals (n_goals x dof). Returns its number of
 * states, in a new array *path (the caller frees it with mf_free), 0 when none was found in the
 * budget (or a tree filled up), -1 on an error of the motion check or of
 * memory. stats: iterations, start tree size, goal tree size. */
int mf_rrt_connect(const Config *c, MotionFn motion, void *context, const double *start, const double *goals,
                   int n_goals, double **path, int64_t *stats)
{
    int dof = c->dof, result = 0;
    if (dof < 1 || dof > 64 || n_goals < 1)
        return -1;
    Tree trees[2] = {{dof, 0, 0, NULL, NULL, NULL}, {dof, 0, 0, NULL, NULL, NULL}};
    const Config *dd = c->dd_radius > 0.0 ? c : NULL;
    if (tree_add(&trees[0], start, -1) < 0)
        result = -1;
    for (int g = 0; g < n_goals && !result; ++g)
        if (tree_add(&trees[1], goals + (long)dof * g, -1) < 0)
            result = -1;
    uint64_t rng = c->seed;
    double end = seconds() + c->budget, target[64];
    int64_t iterations = 0;
    int from_start = 1; /* the tree that grows towards the sample */
    while (!result) {
        if (seconds() >= end) /* the clock costs ~25 ns (vDSO) */
            break;
        if (c->stop && __atomic_load_n(c->stop, __ATOMIC_RELAXED))
            break;
        ++iterations;
        Tree *tree = &trees[from_start ? 0 : 1], *other = &trees[from_start ? 1 : 0];
        if (tree->size >= c->max_states || other->size >= c->max_states)
            break;
        for (int k = 0; k < dof; ++k)
            target[k] = c->lower[k] + (c->upper[k] - c->lower[k]) * ((next_random(&rng) >> 11) * 0x1.0p-53);
        int added, state = grow(tree, from_start, target, c->weight, c->range, motion, context, &added, dd);
        if (state == FAILED) {
            result = -1;
            break;
        }
        if (state == ADVANCED || state == REACHED) {
            /* pull the other tree towards the new state until it gets there or is blocked */
            const double *reached = tree->q + (long)dof * added;
            memcpy(target, reached, sizeof(double) * dof);
            int joined, pulled = ADVANCED;
            while (pulled == ADVANCED)
                pulled = grow(other, !from_start, target, c->weight, c->range, motion, context, &joined, NULL);
            if (pulled == FAILED) {
                result = -1;
                break;
            }
            if (pulled == REACHED) {
                result = from_start ? write_path(&trees[0], added, &trees[1], joined, path)
                                    : write_path(&trees[0], joined, &trees[1], added, path);
                break;
            }
        }
        from_start = c->balance ? trees[0].size <= trees[1].size : !from_start;
    }
    if (result != 0 && c->stop) /* a path, or an error: the race is over */
        __atomic_store_n(c->stop, 1, __ATOMIC_RELAXED);
    if (stats) {
        stats[0] = iterations;
        stats[1] = trees[0].size;
        stats[2] = trees[1].size;
    }
    for (int k = 0; k < 2; ++k)
        free(trees[k].q), free(trees[k].parent), free(trees[k].radius);
    return result;
}

void mf_free(void *p) { free(p); }
