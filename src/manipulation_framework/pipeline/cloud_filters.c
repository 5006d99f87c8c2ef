/* PCL's VoxelGrid and the neighbour distances of its StatisticalOutlierRemoval, compiled.
 *
 * mf_voxel_grid: the points of each cubic leaf replaced by their centroid, leaves found through an
 * open-addressing hash of their integer keys (floor(p / leaf)); sums are taken in point order, as
 * numpy's bincount takes them, and leaves come out in the order of their first point.
 *
 * mf_knn_mean: for every point, the mean distance to its k nearest other points, exact. Points are
 * sorted by cubic cell (edge about the cloud's k-th neighbour distance); a point's k nearest among
 * the 27 cells around its own are final when the k-th is no farther than the nearest face of that
 * block (nothing outside can be nearer). The rest (isolated strays) are marked unresolved and
 * answered by the caller (a KD-tree). The cells are split between threads, joined before return.
 *
 * Tables grow as they fill instead of being sized for the worst case: first touches of memory
 * (page faults) cost more here than the hashing.
 */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* the version of this file's interface that its Python bindings (ABI_VERSION in cloud.py) are
 * written for: change both together; the loader checks it after dlopen */
#define MF_ABI_VERSION 1

int mf_abi_version(void) { return MF_ABI_VERSION; }

enum { MF_OK = 0, MF_NO_MEMORY = -1, MF_OUT_OF_RANGE = -2 };

#define KEY_BITS 21
#define KEY_HALF (1 << (KEY_BITS - 1))

static uint64_t mix(uint64_t x) { /* splitmix64's finaliser */
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

/* the packed key of the cell (edge `cell`) holding p, with its integer coordinates in c;
 * 0 when a coordinate does not fit KEY_BITS (0 is never a key: every field is offset) */
static uint64_t pack(const double *p, double cell, int64_t c[3]) {
    uint64_t key = 0;
    for (int d = 0; d < 3; d++) {
        double k = floor(p[d] / cell);
        if (!(k > -KEY_HALF && k < KEY_HALF - 1)) return 0; /* room for the cells around it */
        c[d] = (int64_t)k;
        key = (key << KEY_BITS) | (uint64_t)(c[d] + KEY_HALF);
    }
    return key;
}

/* keys -> dense ids 0, 1, ... in the order they were first added */
typedef struct {
    uint64_t *keys; /* size slots, 0 = empty */
    int32_t *ids;
    int64_t size, used;
} Table;

static int table_init(Table *t, int64_t expected) {
    t->size = 1024;
    while (t->size < 2 * expected) t->size <<= 1;
    t->used = 0;
    t->keys = calloc((size_t)t->size, sizeof *t->keys);
    t->ids = malloc((size_t)t->size * sizeof *t->ids);
    return t->keys && t->ids ? MF_OK : MF_NO_MEMORY;
}

static void table_free(Table *t) { free(t->keys), free(t->ids); }

static int64_t table_slot(const Table *t, uint64_t key) {
    int64_t s = (int64_t)(mix(key) & (uint64_t)(t->size - 1));
    while (t->keys[s] && t->keys[s] != key) s = (s + 1) & (t->size - 1);
    return s;
}

/* the id of key, a new one when absent; -1 without memory */
static int32_t table_add(Table *t, uint64_t key) {
    int64_t s = table_slot(t, key);
    if (t->keys[s]) return t->ids[s];
    if (2 * (t->used + 1) > t->size) { /* grow at half full */
        Table big = {0};
        big.size = 2 * t->size;
        big.keys = calloc((size_t)big.size, sizeof *big.keys);
        big.ids = malloc((size_t)big.size * sizeof *big.ids);
        if (!big.keys || !big.ids) {
            table_free(&big);
            return -1;
        }
        for (int64_t o = 0; o < t->size; o++)
            if (t->keys[o]) {
                int64_t b = table_slot(&big, t->keys[o]);
                big.keys[b] = t->keys[o], big.ids[b] = t->ids[o];
            }
        big.used = t->used;
        table_free(t);
        *t = big;
        s = table_slot(t, key);
    }
    t->keys[s] = key;
    t->ids[s] = (int32_t)t->used;
    return (int32_t)t->used++;
}

/* out: at most n x 3 centroids; *n_out their count. MF_OUT_OF_RANGE when a key does not fit 21 bits
 * (the cloud spans a million leaves along an axis): the caller uses its general path. */
int mf_voxel_grid(const double *pts, int64_t n, double leaf, double *out, int64_t *n_out) {
    *n_out = 0;
    if (n <= 0) return MF_OK;
    Table t = {0};
    int64_t *counts = malloc((size_t)n * sizeof *counts); /* touched only as far as there are leaves */
    int status = counts ? table_init(&t, n / 8) : MF_NO_MEMORY;
    int32_t at = -1;
    uint64_t last = 0;
    for (int64_t i = 0; i < n && status == MF_OK; i++) {
        const double *p = pts + 3 * i;
        int64_t c[3];
        uint64_t key = pack(p, leaf, c);
        if (!key) {
            status = MF_OUT_OF_RANGE;
        } else if (key != last) { /* depth images are ordered: neighbours share leaves */
            int64_t before = t.used;
            at = table_add(&t, key), last = key;
            if (at < 0) {
                status = MF_NO_MEMORY;
            } else if (t.used > before) {
                memset(out + 3 * at, 0, 3 * sizeof *out);
                counts[at] = 0;
            }
        }
        if (status == MF_OK) {
            double *m = out + 3 * at;
            m[0] += p[0], m[1] += p[1], m[2] += p[2];
            counts[at]++;
        }
    }
    if (status == MF_OK) {
        for (int64_t j = 0; j < t.used; j++)
            for (int d = 0; d < 3; d++) out[3 * j + d] /= (double)counts[j];
        *n_out = t.used;
    }
    table_free(&t), free(counts);
    return status;
}

/* radix sort of (key, index) pairs by key, 11 bits a pass; passes where every key has the same digit
 * are skipped (cell keys of a cloud span few of their 63 bits) */
static int sort_keys(uint64_t *key, int32_t *index, int64_t n) {
    uint64_t *k2 = malloc((size_t)n * sizeof *k2);
    int32_t *i2 = malloc((size_t)n * sizeof *i2);
    if (!k2 || !i2) {
        free(k2), free(i2);
        return MF_NO_MEMORY;
    }
    for (int shift = 0; shift < 64; shift += 11) {
        int64_t count[2049] = {0};
        for (int64_t i = 0; i < n; i++) count[((key[i] >> shift) & 2047) + 1]++;
        if (count[((key[0] >> shift) & 2047) + 1] == n) continue;
        for (int d = 0; d < 2048; d++) count[d + 1] += count[d];
        for (int64_t i = 0; i < n; i++) {
            int64_t at = count[(key[i] >> shift) & 2047]++;
            k2[at] = key[i], i2[at] = index[i];
        }
        memcpy(key, k2, (size_t)n * sizeof *key);
        memcpy(index, i2, (size_t)n * sizeof *index);
    }
    free(k2), free(i2);
    return MF_OK;
}

/* the points sorted by cell (x, then y, then z): the cells of one column (x, y) and a run of z are
 * neighbours in memory, and a sweep over the cells in order finds each neighbour with a cursor that
 * only moves forward */
typedef struct {
    double cell;
    int64_t cells;
    double *x, *y, *z;   /* n: the points in cell order */
    int32_t *index;      /* n: the original index of each */
    uint64_t *cell_key;  /* cells, ascending */
    int32_t *cell_start; /* cells + 1: cell j holds points cell_start[j] .. cell_start[j + 1] */
} Grid;

static void grid_free(Grid *g) { free(g->x), free(g->y), free(g->z), free(g->index), free(g->cell_key), free(g->cell_start); }

static int grid_build(Grid *g, const double *pts, int64_t n, double cell) {
    g->cell = cell;
    uint64_t *key = malloc((size_t)n * sizeof *key);
    g->index = malloc((size_t)n * sizeof *g->index);
    g->x = malloc((size_t)n * sizeof *g->x);
    g->y = malloc((size_t)n * sizeof *g->y);
    g->z = malloc((size_t)n * sizeof *g->z);
    g->cell_key = malloc((size_t)n * sizeof *g->cell_key);
    g->cell_start = malloc((size_t)(n + 1) * sizeof *g->cell_start);
    int status = key && g->index && g->x && g->y && g->z && g->cell_key && g->cell_start ? MF_OK : MF_NO_MEMORY;
    for (int64_t i = 0; i < n && status == MF_OK; i++) {
        int64_t c[3];
        if (!(key[i] = pack(pts + 3 * i, cell, c))) status = MF_OUT_OF_RANGE;
        g->index[i] = (int32_t)i;
    }
    if (status == MF_OK) status = sort_keys(key, g->index, n);
    if (status == MF_OK) {
        g->cells = 0;
        for (int64_t s = 0; s < n; s++) {
            const double *p = pts + 3 * g->index[s];
            g->x[s] = p[0], g->y[s] = p[1], g->z[s] = p[2];
            if (s == 0 || key[s] != key[s - 1]) {
                g->cell_key[g->cells] = key[s];
                g->cell_start[g->cells++] = (int32_t)s;
            }
        }
        g->cell_start[g->cells] = (int32_t)n;
    }
    free(key);
    return status;
}

static void unpack(uint64_t key, int64_t c[3]) {
    const uint64_t mask = (1ULL << KEY_BITS) - 1;
    c[0] = (int64_t)((key >> (2 * KEY_BITS)) & mask) - KEY_HALF;
    c[1] = (int64_t)((key >> KEY_BITS) & mask) - KEY_HALF;
    c[2] = (int64_t)(key & mask) - KEY_HALF;
}

/* best: the k smallest squared distances so far, ascending; *found how many */
static void offer(double *best, int k, int *found, double d2) {
    if (*found == k && d2 >= best[k - 1]) return;
    int j = *found < k ? (*found)++ : k - 1;
    while (j > 0 && best[j - 1] > d2) {
        best[j] = best[j - 1];
        j--;
    }
    best[j] = d2;
}

/* the squared distance from p to the outside of the block of 27 cells around cell c */
static double outside2(double cell, const double p[3], const int64_t c[3]) {
    double near = INFINITY;
    for (int d = 0; d < 3; d++) {
        double low = p[d] - (double)(c[d] - 1) * cell;
        double high = (double)(c[d] + 2) * cell - p[d];
        near = fmin(near, fmin(low, high));
    }
    return near < 0 ? 0 : near * near;
}

/* the k nearest of the points sorted[lo .. hi) other than `self` offered to best */
static void scan_run(const Grid *g, int32_t lo, int32_t hi, const double p[3], int32_t self, double *best, int k,
                     int *found) {
    for (int32_t j = lo; j < hi; j++) {
        double dx = p[0] - g->x[j], dy = p[1] - g->y[j], dz = p[2] - g->z[j];
        if (j != self) offer(best, k, found, dx * dx + dy * dy + dz * dz);
    }
}

/* the median over sample points of the distance to their k-th nearest other point */
static double sample_distance(const double *pts, int64_t n, int k) {
    enum { SAMPLES = 9 }; /* each costs a pass over the cloud */
    double kth[SAMPLES], best[64];
    int samples = n < SAMPLES ? (int)n : SAMPLES, kk = k < 64 ? k : 64;
    for (int s = 0; s < samples; s++) {
        int64_t i = (int64_t)s * n / samples;
        int found = 0;
        for (int64_t j = 0; j < n; j++) {
            if (j == i) continue;
            const double *p = pts + 3 * i, *q = pts + 3 * j;
            double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
            offer(best, kk, &found, dx * dx + dy * dy + dz * dz);
        }
        kth[s] = best[kk - 1];
    }
    for (int a = 1; a < samples; a++) /* insertion sort: the median */
        for (int b = a; b > 0 && kth[b - 1] > kth[b]; b--) {
            double t = kth[b];
            kth[b] = kth[b - 1], kth[b - 1] = t;
        }
    return sqrt(kth[samples / 2]);
}

/* the 9 columns (dx, dy) of a block, its own first: near candidates fill the k best early, so that
 * fewer of the farther ones enter them */
static const int8_t COLUMNS[9][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {-1, 1}, {1, -1}, {1, 1}};

typedef struct {
    const Grid *g;
    int k;
    int64_t first, last; /* the cells this worker answers */
    double *mean;
    uint8_t *resolved;
    int status;
} Job;

/* the points of cells first .. last: their k nearest within the block of 27 cells around their own */
static void *knn_cells(void *arg) {
    Job *job = arg;
    const Grid *g = job->g;
    const int k = job->k;
    double *best = malloc((size_t)k * sizeof *best);
    if (!best) {
        job->status = MF_NO_MEMORY;
        return NULL;
    }
    int64_t cursor[9] = {0}; /* per column, moving forward only: the cells are swept in key order */
    for (int64_t cl = job->first; cl < job->last; cl++) {
        uint64_t key = g->cell_key[cl];
        int64_t c[3];
        unpack(key, c);
        int32_t lo[9], hi[9]; /* per column: the points of its cells at z - 1 .. z + 1 */
        for (int col = 0; col < 9; col++) {
            uint64_t base = key + ((uint64_t)COLUMNS[col][0] << (2 * KEY_BITS)) + ((uint64_t)COLUMNS[col][1] << KEY_BITS);
            int64_t a = cursor[col];
            while (a < g->cells && g->cell_key[a] < base - 1) a++;
            int64_t b = cursor[col] = a;
            while (b < g->cells && g->cell_key[b] <= base + 1) b++;
            lo[col] = g->cell_start[a], hi[col] = g->cell_start[b];
        }
        for (int32_t s = g->cell_start[cl]; s < g->cell_start[cl + 1]; s++) {
            const double p[3] = {g->x[s], g->y[s], g->z[s]};
            int found = 0;
            for (int col = 0; col < 9; col++) scan_run(g, lo[col], hi[col], p, s, best, k, &found);
            int32_t i = g->index[s];
            job->resolved[i] = (uint8_t)(found == k && best[k - 1] <= outside2(g->cell, p, c));
            if (job->resolved[i]) {
                double sum = 0;
                for (int j = 0; j < k; j++) sum += sqrt(best[j]);
                job->mean[i] = sum / k;
            }
        }
    }
    free(best);
    return NULL;
}

/* mean[i]: the mean distance from point i to its k nearest other points (n > k >= 1), summed in
 * ascending order, on `threads` threads; resolved[i] = 0 for a point whose k nearest may lie beyond
 * the block of cells around its own (mean[i] is then unset). cell <= 0: from the k-th neighbour
 * distances of a sample of the cloud. MF_OUT_OF_RANGE when a cell key does not fit: the caller
 * uses its general path. */
int mf_knn_mean(const double *pts, int64_t n, int32_t k, double cell, int32_t threads, double *mean,
                uint8_t *resolved) {
    enum { MAX_THREADS = 16, MIN_CELLS = 2048 }; /* cells per thread worth starting it */
    if (n <= k || k < 1) return MF_OUT_OF_RANGE;
    if (!(cell > 0)) cell = 1.3 * sample_distance(pts, n, k); /* most points end in their block */
    if (!(cell > 1e-6)) cell = 1e-6;                          /* duplicates */
    Grid g = {0};
    int status = grid_build(&g, pts, n, cell);
    if (status == MF_OK) {
        int workers = threads < 1 ? 1 : (threads > MAX_THREADS ? MAX_THREADS : threads);
        while (workers > 1 && g.cells < (int64_t)workers * MIN_CELLS) workers--;
        Job jobs[MAX_THREADS];
        pthread_t ids[MAX_THREADS];
        int started[MAX_THREADS] = {0};
        for (int w = 0; w < workers; w++) {
            jobs[w] = (Job){&g, k, g.cells * w / workers, g.cells * (w + 1) / workers, mean, resolved, MF_OK};
            if (w > 0) started[w] = pthread_create(&ids[w], NULL, knn_cells, &jobs[w]) == 0;
        }
        knn_cells(&jobs[0]);
        for (int w = 1; w < workers; w++) {
            if (started[w]) pthread_join(ids[w], NULL);
            else knn_cells(&jobs[w]); /* no thread: this one does it */
            status = jobs[w].status != MF_OK ? jobs[w].status : status;
        }
        status = jobs[0].status != MF_OK ? jobs[0].status : status;
    }
    grid_free(&g);
    return status;
}
