/* RRT-Connect (Kuffner and LaValle 2000) in joint space, as OMPL's geometric::RRTConnect runs it
 * but for which tree grows (`balance`, below), which samples it takes (dynamic domains, below) and
 * when an edge gets its whole check (lazily, below):
 * a tree from the start and one from the goals grow towards uniform samples, at most `range`
 * (Euclidean, each joint weighted) per edge, and after every extension the other tree is pulled
 * towards the new state edge by edge until it reaches it (a path) or is blocked. Nearest
 * neighbours are a linear scan (trees of a few thousand states). Edges are checked by a function
 * the caller passes (the collision kernel's whole-edge check), start tree edges from parent to
 * child, goal tree edges from child to parent, as OMPL does. A lazy search (a `screen` passed:
 * the kernel's look at an edge's end and every eighth sample) grows its trees over screened edges
 * and gives the whole check only to the edges of a path found (Bohlin and Kavraki's lazy
 * evaluation): a boxed-in tree's many edges never on the path skip it; with `reduce`, the path's
 * waypoints are reduced first and only the edges kept get it. Searches racing in threads
 * share a stop flag: the first to find a path raises it, and the others end at their next
 * iteration. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* the version of this file's interface (structs, functions) that its Python bindings (ABI_VERSION in
 * compiled_planners.py) are written for: change both together; the loader checks it after dlopen */
#define MF_ABI_VERSION 7

int mf_abi_version(void) { return MF_ABI_VERSION; }

/* 1 when the edge a -> b is free, 0 when not, < 0 on an error; a screen (a lazy search's first
 * look) also answers 2: free, and its whole check done */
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
    /* 1: a path found is returned with its waypoints reduced (`reduce_path`), only the edges kept
     * checked whole; 0: every edge of it (`verify_branch`) */
    int32_t reduce;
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
    uint8_t *flags;  /* WHOLE, EAGER */
} Tree;

/* a state's flags: the edge from its parent has had its whole check (roots have it); its
 * children's edges get the whole check at once (the screen once passed an edge near it wrongly,
 * or near an ancestor: a region the screen misjudges is searched without it) */
enum { WHOLE = 1, EAGER = 2 };

static int tree_add(Tree *t, const double *q, int parent, int flags)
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
        uint8_t *nw = realloc(t->flags, capacity);
        if (nw)
            t->flags = nw;
        if (!nq || !np_ || !nr || !nw)
            return -1;
        t->capacity = capacity;
    }
    memcpy(t->q + (long)t->dof * t->size, q, sizeof(double) * t->dof);
    t->parent[t->size] = parent;
    t->radius[t->size] = INFINITY;
    t->flags[t->size] = (uint8_t)flags;
    return t->size++;
}

/* Removes state i and every state below it; states keep their order (a parent before its children). */
static int tree_prune(Tree *t, int i)
{
    int32_t *map = malloc(sizeof(int32_t) * t->size);
    if (!map)
        return -1;
    int size = i;
    for (int j = 0; j < i; ++j)
        map[j] = j;
    map[i] = -1;
    for (int j = i + 1; j < t->size; ++j) {
        int parent = t->parent[j];
        if (parent >= 0 && map[parent] < 0) {
            map[j] = -1;
            continue;
        }
        map[j] = size;
        memmove(t->q + (long)t->dof * size, t->q + (long)t->dof * j, sizeof(double) * t->dof);
        t->parent[size] = parent >= 0 ? map[parent] : -1;
        t->radius[size] = t->radius[j];
        t->flags[size] = t->flags[j];
        ++size;
    }
    t->size = size;
    free(map);
    return 0;
}

/* How a search checks its edges: `motion`'s whole check, after a lazy search's `screen` (NULL:
 * none, every edge whole at once); `stop` is the race's flag (NULL: alone). */
typedef struct {
    MotionFn motion, screen;
    void *context;
    int32_t *stop;
    int64_t checks, failures; /* whole checks a lazy search deferred and made; of those, failed */
} Edges;

/* The whole check of the edge that joins state i of tree t to its parent (ends a -> b, the way the
 * tree's edges are checked): 1 when free (i is WHOLE from then on), 0 when not (i and the states
 * below it are pruned, and its parent checks its children's edges whole at once), -1 on an error. */
static int check_tree_edge(Tree *t, int i, const double *a, const double *b, Edges *e)
{
    int free = e->motion(e->context, a, b);
    ++e->checks;
    if (free == 1) {
        t->flags[i] |= WHOLE;
        return 1;
    }
    if (free == 0) {
        ++e->failures;
        t->flags[t->parent[i]] |= EAGER;
        return tree_prune(t, i) < 0 ? -1 : 0;
    }
    return -1;
}

/* The whole check of each edge between state `leaf` and its root not checked whole yet, from the
 * root out (an edge near the root serves every later path through it): 1 when all are free, 0
 * when one is not (its state and those below it are pruned), 2 when the race ended first (a
 * racer that lost stops between edges, not after its path's last), -1 on an error. */
static int verify_branch(Tree *t, int is_start, int leaf, Edges *e)
{
    int depth = 0;
    for (int i = leaf; i >= 0; i = t->parent[i])
        ++depth;
    int32_t *branch = malloc(sizeof(int32_t) * depth);
    if (!branch)
        return -1;
    int k = depth;
    for (int i = leaf; i >= 0; i = t->parent[i])
        branch[--k] = i;
    int result = 1;
    for (k = 1; k < depth && result == 1; ++k) {
        int i = branch[k];
        if (t->flags[i] & WHOLE)
            continue;
        if (e->stop && __atomic_load_n(e->stop, __ATOMIC_RELAXED)) {
            result = 2;
            break;
        }
        const double *q = t->q + (long)t->dof * i, *up = t->q + (long)t->dof * t->parent[i];
        result = check_tree_edge(t, i, is_start ? up : q, is_start ? q : up, e);
    }
    free(branch);
    return result;
}

/* Does b lie on the segment a -> c, strictly between its ends (to rounding: the connect steps of
 * a pull put their states on one line up to ~1e-15)? */
static int between(int dof, const double *a, const double *b, const double *c)
{
    double chord2 = 0.0, dot = 0.0;
    for (int k = 0; k < dof; ++k) {
        chord2 += (c[k] - a[k]) * (c[k] - a[k]);
        dot += (b[k] - a[k]) * (c[k] - a[k]);
    }
    double u = dot / fmax(chord2, 1e-300);
    if (!(u > 0.0 && u < 1.0))
        return 0;
    for (int k = 0; k < dof; ++k)
        if (fabs(a[k] + u * (c[k] - a[k]) - b[k]) > 1e-12)
            return 0;
    return 1;
}

/* The path root(start) -> a == b -> root(goal) with its waypoints reduced, into a new array *path
 * (*n states): collinear waypoints dropped, then from the start on, each kept waypoint joined to
 * the farthest waypoint a straight edge reaches, that edge checked whole. Where only the next
 * waypoint is reached, the tree edges between them get the whole check if they lack it; one that
 * fails is pruned with the states below it (returns 0: the search goes on). So only the edges
 * of the reduced path are checked whole, not the whole tree branch (the shortcutter would drop
 * most of it). 1: a path, 2: the race ended first, -1: an error. */
static int reduce_path(Tree trees[2], int a, int b, Edges *e, double **path, int *n_out)
{
    int dof = trees[0].dof, to_a = 0, n;
    for (int i = a; i >= 0; i = trees[0].parent[i])
        ++to_a;
    n = to_a;
    for (int i = trees[1].parent[b]; i >= 0; i = trees[1].parent[i])
        ++n;
    /* the raw path's states, and each edge's owner: the tree and the state whose parent edge it is */
    const double **q = malloc(sizeof(double *) * n);
    int32_t *owner = malloc(sizeof(int32_t) * 2 * n), *kept = malloc(sizeof(int32_t) * n);
    int32_t *out = malloc(sizeof(int32_t) * n);
    int result = 1, m = 0, count = 0;
    if (!q || !owner || !kept || !out) {
        result = -1;
        goto done;
    }
    int k = to_a;
    for (int i = a; i >= 0; i = trees[0].parent[i]) {
        q[--k] = trees[0].q + (long)dof * i;
        if (k > 0)
            owner[2 * (k - 1)] = 0, owner[2 * (k - 1) + 1] = i;
    }
    k = to_a - 1;
    for (int i = b; trees[1].parent[i] >= 0; i = trees[1].parent[i], ++k) {
        q[k + 1] = trees[1].q + (long)dof * trees[1].parent[i];
        owner[2 * k] = 1, owner[2 * k + 1] = i;
    }
    kept[m++] = 0;
    for (k = 1; k + 1 < n; ++k)
        if (!between(dof, q[kept[m - 1]], q[k], q[k + 1]))
            kept[m++] = k;
    kept[m++] = n - 1;
    out[count++] = 0;
    for (int i = 0; i < m - 1 && result == 1;) {
        int j = m - 1;
        for (; j > i + 1; --j) {
            if (e->stop && __atomic_load_n(e->stop, __ATOMIC_RELAXED)) {
                result = 2;
                break;
            }
            int free = e->motion(e->context, q[kept[i]], q[kept[j]]);
            if (free < 0)
                result = -1;
            if (free != 0)
                break;
        }
        if (result != 1)
            break;
        if (j == i + 1) { /* only the next waypoint: the tree edges between them, whole */
            for (k = kept[i]; k < kept[j] && result == 1; ++k) {
                Tree *t = &trees[owner[2 * k]];
                int s = owner[2 * k + 1];
                if (t->flags[s] & WHOLE)
                    continue;
                if (e->stop && __atomic_load_n(e->stop, __ATOMIC_RELAXED)) {
                    result = 2;
                    break;
                }
                result = check_tree_edge(t, s, q[k], q[k + 1], e);
            }
        }
        out[count++] = j;
        i = j;
    }
    if (result == 1) {
        double *states = malloc(sizeof(double) * dof * count);
        if (!states) {
            result = -1;
            goto done;
        }
        for (k = 0; k < count; ++k)
            memcpy(states + (long)dof * k, q[kept[out[k]]], sizeof(double) * dof);
        *path = states;
        *n_out = count;
    }
done:
    free(q), free(owner), free(kept), free(out);
    return result;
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

/* One extension of `t` towards `target`: at most range long, its edge screened (lazy `e`) or
 * checked whole; the new state's index in *added. With `dd` (a sample, dynamic domains on), a
 * target beyond the nearest state's domain is REJECTED unchecked, and the domain follows the
 * outcome. */
static int grow(Tree *t, int is_start, const double *target, const double *w, double range, Edges *e, int *added,
                const Config *dd)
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
    int inherited = t->flags[near] & EAGER, eager = !e->screen || inherited;
    MotionFn check = eager ? e->motion : e->screen;
    int free = is_start ? check(e->context, from, q) : check(e->context, q, from);
    if (free < 0)
        return FAILED;
    if (dd && !free)
        *radius = isinf(*radius) ? dd->dd_radius : fmax(*radius * (1.0 - dd->dd_alpha), dd->dd_min_radius);
    else if (dd && !isinf(*radius))
        *radius *= 1.0 + dd->dd_alpha;
    if (!free)
        return TRAPPED;
    if ((*added = tree_add(t, q, near, (eager || free == 2 ? WHOLE : 0) | inherited)) < 0)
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
 * budget (or a tree filled up), -1 on an error of the motion check or of memory. With a `screen`
 * (NULL: none) the search is lazy: the trees grow over edges that pass the screen, and only the
 * edges of a path found get `motion`'s whole check, each once; an edge that fails it is cut from
 * its tree with the states below it, and the search goes on. Every edge of a returned path has
 * passed `motion`. stats: iterations, start tree size, goal tree size, whole checks a lazy search
 * deferred and made, and how many of those failed. */
int mf_rrt_connect(const Config *c, MotionFn motion, MotionFn screen, void *context, const double *start,
                   const double *goals, int n_goals, double **path, int64_t *stats)
{
    int dof = c->dof, result = 0;
    if (dof < 1 || dof > 64 || n_goals < 1)
        return -1;
    Tree trees[2] = {{dof, 0, 0, NULL, NULL, NULL, NULL}, {dof, 0, 0, NULL, NULL, NULL, NULL}};
    const Config *dd = c->dd_radius > 0.0 ? c : NULL;
    Edges e = {motion, screen, context, c->stop, 0, 0};
    if (tree_add(&trees[0], start, -1, WHOLE) < 0)
        result = -1;
    for (int g = 0; g < n_goals && !result; ++g)
        if (tree_add(&trees[1], goals + (long)dof * g, -1, WHOLE) < 0)
            result = -1;
    uint64_t rng = c->seed;
    double end = seconds() + c->budget, target[64];
    int64_t iterations = 0;
    int from_start = 1; /* the tree that grows towards the sample */
    /* the clock (~25 ns, vDSO) is read after an iteration that checked an edge, and every 64th:
     * a sample its dynamic domain rejects costs a scan of the tree, which on a boxed-in tree of a
     * few dozen states costs about as much as the clock (the Fetch's shelves: 10 % of a search) */
    int timed = 1;
    while (!result) {
        if ((timed || (iterations & 63) == 0) && seconds() >= end)
            break;
        if (c->stop && __atomic_load_n(c->stop, __ATOMIC_RELAXED))
            break;
        ++iterations;
        Tree *tree = &trees[from_start ? 0 : 1], *other = &trees[from_start ? 1 : 0];
        if (tree->size >= c->max_states || other->size >= c->max_states)
            break;
        for (int k = 0; k < dof; ++k)
            target[k] = c->lower[k] + (c->upper[k] - c->lower[k]) * ((next_random(&rng) >> 11) * 0x1.0p-53);
        int added, state = grow(tree, from_start, target, c->weight, c->range, &e, &added, dd);
        timed = state != REJECTED;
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
                pulled = grow(other, !from_start, target, c->weight, c->range, &e, &joined, NULL);
            if (pulled == FAILED) {
                result = -1;
                break;
            }
            if (pulled == REACHED) {
                int a = from_start ? added : joined, b = from_start ? joined : added;
                /* the goal's branch first: a tree boxed in holds the edges likelier to fail (an
                 * eager search's edges are all whole: nothing to check) */
                if (c->reduce) {
                    int n = 0, whole = reduce_path(trees, a, b, &e, path, &n);
                    if (whole < 0)
                        result = -1;
                    if (whole == 1)
                        result = n;
                    if (whole != 0)
                        break; /* a path, an error, or another racer's path won */
                } else {
                    int whole = verify_branch(&trees[1], 0, b, &e);
                    if (whole == 1)
                        whole = verify_branch(&trees[0], 1, a, &e);
                    if (whole < 0) {
                        result = -1;
                        break;
                    }
                    if (whole == 2)
                        break; /* another racer's path won */
                    if (whole == 1) {
                        result = write_path(&trees[0], a, &trees[1], b, path);
                        break;
                    }
                }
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
        stats[3] = e.checks;
        stats[4] = e.failures;
    }
    for (int k = 0; k < 2; ++k)
        free(trees[k].q), free(trees[k].parent), free(trees[k].radius), free(trees[k].flags);
    return result;
}

void mf_free(void *p) { free(p); }
