/* Conservative sphere-tree collision pre-check of many states of one move group.
 *
 * For every state: forward kinematics of the group's joints (a chain, or chains below one base:
 * each joint's parent by index, parents first), then each moving body's sphere tree
 * against every obstacle part it is checked with (exact boxes, cylinders, spheres; static
 * sphere trees; the OctoMap's occupancy grid) and against every checked moving body. Near robot
 * link pairs look up their pair table first (a certified clearance, or a contact witness); a
 * capsule per body rejects far pairs before any tree is opened. A pair is reported as a
 * suspect when two leaf spheres (or a leaf and a primitive) touch; a pair whose trees stay
 * apart is free for certain, since the trees enclose the exact geometry. Mesh leaves against
 * boxes and spheres are decided by their triangles. Suspects are answered exactly by FCL in
 * Python. mf_edge runs motion_valid's samples and refinement rounds of one edge, and
 * mf_motion_free a whole edge with them (FCL through a callback).
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* the version of this file's interface (structs, functions) that its Python bindings (ABI_VERSION in
 * sphere_kernel.py) are written for: change both together; the loader checks it after dlopen */
#define MF_ABI_VERSION 9

int mf_abi_version(void) { return MF_ABI_VERSION; }

/* the constants shared with Python are defined there (PartKind, the pair tables' layout) and
 * passed as -D flags: building without them is an error, not a silent default */
#if !defined(MF_PART_BOX) || !defined(MF_PART_CYLINDER) || !defined(MF_PART_SPHERE) || !defined(MF_PART_TREE) || \
    !defined(MF_PART_GRID) || !defined(TABLE_SUB) || !defined(TABLE_LEVELS) || !defined(MF_GRID_LEVELS)
#error "build through sphere_kernel.py: it passes the shared constants as -D flags"
#endif

typedef struct {
    int32_t dof;
    const double *root;       /* 12: planning frame <- chain base, 3x4 row-major */
    const double *pre;        /* dof x 12: fixed transform before each joint */
    const double *axis;       /* dof x 3 */
    const int32_t *prismatic; /* dof */
    const int32_t *parent;    /* dof: the joint each joint's frame hangs from, -1 the base; parents come first */
    /* all sphere-tree nodes; a node's children are left/right, both -1 at a leaf */
    const double *node_c;     /* N x 3, in the owner's frame */
    const double *node_r;     /* N */
    const int32_t *node_l;
    const int32_t *node_rt;
    const int32_t *body_probe_start, *body_probe_count; /* B: rows of `probe` */
    const double *probe; /* P x 3: vertices of each body's mesh triangles, in its joint frame */
    const int32_t *node_tri_start; /* N: mesh leaves hold their triangles (owner frame) */
    const int32_t *node_tri_count; /* N: 0 for inner nodes and solid cells */
    const double *tri;             /* T x 9 */
    int32_t n_bodies;
    const int32_t *body_joint; /* B */
    const int32_t *body_root;  /* B */
    const double *body_capsule; /* B x 7: a capsule holding the body's tree: segment ends (joint frame), radius */
    /* bodies on one joint (the UR wrist 3 carries a dozen) share a sphere that holds them all:
     * far from it, none of them needs a look */
    int32_t n_groups;
    const int32_t *body_group;  /* B: group of the body, -1 none */
    const int32_t *group_joint; /* G */
    const double *group_sphere; /* G x 4: centre (joint frame), radius */
    const double *group_capsule; /* G x 7: a capsule holding them all: segment ends (joint frame), radius (< 0: none) */
    int32_t n_obstacles;
    const uint8_t *check;      /* B x n_obstacles */
    int32_t n_parts;
    const int32_t *part_kind;  /* MF_PART_BOX, _CYLINDER, _SPHERE, _TREE (a sphere tree), _GRID (occupancy grid) */
    const int32_t *part_owner; /* obstacle index */
    const double *part_pose;   /* P x 12 (planning frame) */
    const double *part_size;   /* P x 3: box half extents; cylinder radius, half length; sphere radius */
    const int32_t *part_root;  /* P: tree root for kind 3, grid index for kind 4 */
    const double *part_bound;  /* P x 4: enclosing sphere centre, radius */
    int32_t n_pairs;
    const int32_t *pair_a;
    const int32_t *pair_b;
    /* occupancy grids (the OctoMap): level 0's cells are the voxels, on their lattice; a cell of level
     * L + 1 is occupied when one of the 2 x 2 x 2 of level L it covers is; nothing is occupied outside
     * a grid, and a grid answers for spheres up to `margin` wide (a cropped one leaves out voxels) */
    const double *grid_origin; /* G x 3, in the part's frame: the corner of cell (0, 0, 0) */
    const int32_t *grid_shape; /* G x 3: level 0 */
    const double *grid_cell;   /* G: level 0's cell edge */
    const double *grid_margin; /* G */
    const int32_t *grid_levels;      /* G: levels held (<= MF_GRID_LEVELS) */
    const int32_t *grid_level_shape; /* G x MF_GRID_LEVELS x 3 */
    const uint8_t *const *grid_occ;  /* G x MF_GRID_LEVELS: row-major (x, y, z) occupancy of each level */
    /* pair tables: lower bounds of a robot link pair's distance at the nodes of a periodic grid
     * over the (at most two) joints its relative pose depends on; a node's cell may be refined by
     * TABLE_SUB^n sub-nodes of the next level, and so on (TABLE_LEVELS levels at most); at q
     * each level's nearest node value minus lever * offset bounds it */
    const int32_t *table_count;   /* T: joints of each table (0-2) */
    const int32_t *table_joints;  /* T x 2 */
    const double *table_lower;    /* T x 2 */
    const double *table_levers;   /* T x 2: m per rad */
    const double *table_step;     /* T */
    const int32_t *table_size;    /* T */
    /* T x TABLE_LEVELS (NULL beyond a table's levels): level 0 has size^n nodes, level L > 0
     * rows of TABLE_SUB^n sub-nodes, one row per refined cell of level L - 1 */
    const float *const *table_distance;
    const int32_t *const *table_child; /* row of the next level refining the node's cell, -1 none */
    /* at nodes in contact, two intersecting triangles (a << 32 | b, -1 none), indexed from
     * table_tri_a / table_tri_b: the contact very likely holds in the rest of the cell too */
    const int64_t *const *table_witness;
    const int64_t *table_tri_a;               /* T: first triangle of the pair's first tree */
    const int64_t *table_tri_b;               /* T: ... and of its second */
    const int32_t *pair_table;    /* n_pairs: table of each body pair, -1 none */
    const int32_t *bo_table;      /* B x n_obstacles: table of each body / static link pair, -1 none */
    int32_t tri_budget;           /* triangle pairs tested per mesh pair before it goes to FCL */
    /* how far a joint's turn can move each body (B x dof) and each pair's bodies relative to each
     * other (n_pairs x dof), m per rad: an edge's near margins are half of what its step moves */
    const double *body_levers;
    const double *pair_levers;
    /* a pair whose table is of the outer body's sweep without some outlying leaves (decision 47):
     * where the table clears the pair, those leaves (global nodes, of body pair_b when
     * residual_in_b, else of pair_a) are still tested against the inner body's tree */
    const int32_t *pair_residual_start; /* n_pairs */
    const int32_t *pair_residual_count; /* n_pairs */
    const int32_t *pair_residual_in_b;  /* n_pairs */
    const double *pair_residual_reach;  /* n_pairs, m: the leaves are within this of the sweep (0 none) */
    const int32_t *residual_node;
} Model;

#define STACK 2048

static void compose(const double *a, const double *b, double *out)
{
    /* out = a @ b for 3x4 affine transforms */
    for (int i = 0; i < 3; ++i) {
        const double *r = a + 4 * i;
        for (int j = 0; j < 4; ++j)
            out[4 * i + j] = r[0] * b[j] + r[1] * b[4 + j] + r[2] * b[8 + j];
        out[4 * i + 3] += r[3];
    }
}

static void joint_motion(const double *axis, double q, int prismatic, double *m)
{
    memset(m, 0, 12 * sizeof(double));
    if (prismatic) {
        m[0] = m[5] = m[10] = 1.0;
        m[3] = q * axis[0];
        m[7] = q * axis[1];
        m[11] = q * axis[2];
        return;
    }
    double x = axis[0], y = axis[1], z = axis[2];
    double c = cos(q), s = sin(q), t = 1.0 - c;
    m[0] = t * x * x + c;     m[1] = t * x * y - s * z; m[2] = t * x * z + s * y;
    m[4] = t * x * y + s * z; m[5] = t * y * y + c;     m[6] = t * y * z - s * x;
    m[8] = t * x * z - s * y; m[9] = t * y * z + s * x; m[10] = t * z * z + c;
}

static void forward(const Model *m, const double *q, double *frames)
{
    double tmp[12], motion[12];
    for (int i = 0; i < m->dof; ++i) {
        const double *prev = m->parent[i] < 0 ? m->root : frames + 12 * m->parent[i];
        compose(prev, m->pre + 12 * i, tmp);
        joint_motion(m->axis + 3 * i, q[i], m->prismatic[i], motion);
        compose(tmp, motion, frames + 12 * i);
    }
}

/* The lowest joint above both joints a and b, each counted above itself (-1: the base). */
static int common_above(const Model *m, int a, int b)
{
    while (a != b) {
        if (a > b)
            a = m->parent[a];
        else
            b = m->parent[b];
    }
    return a;
}

static inline void place(const double *t, const double *c, double *out)
{
    out[0] = t[0] * c[0] + t[1] * c[1] + t[2] * c[2] + t[3];
    out[1] = t[4] * c[0] + t[5] * c[1] + t[6] * c[2] + t[7];
    out[2] = t[8] * c[0] + t[9] * c[1] + t[10] * c[2] + t[11];
}

/* place's inverse: the point w (in the frame t places into) in t's own frame, R^T (w - p) */
static inline void unplace(const double *t, const double *w, double *out)
{
    double d[3] = {w[0] - t[3], w[1] - t[7], w[2] - t[11]};
    for (int k = 0; k < 3; ++k)
        out[k] = t[k] * d[0] + t[4 + k] * d[1] + t[8 + k] * d[2];
}

/* fmin/fmax without their NaN rules, so that they inline */
static inline double min2(double a, double b) { return a < b ? a : b; }
static inline double max2(double a, double b) { return a > b ? a : b; }

static inline double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* Is part p a primitive (box, sphere, cylinder), tested in its own frame? */
static inline int primitive_part(const Model *m, int p)
{
    return m->part_kind[p] != MF_PART_TREE && m->part_kind[p] != MF_PART_GRID;
}

/* Does the sphere (centre l in part p's own frame, radius r) touch part p (a primitive)? */
static inline int sphere_touches_part(const Model *m, int p, const double *l, double r)
{
    const double *size = m->part_size + 3 * p;
    if (m->part_kind[p] == MF_PART_SPHERE)
        return l[0] * l[0] + l[1] * l[1] + l[2] * l[2] < (r + size[0]) * (r + size[0]);
    if (m->part_kind[p] == MF_PART_BOX) {
        double e2 = 0.0;
        for (int k = 0; k < 3; ++k) {
            double e = fabs(l[k]) - size[k];
            if (e > 0.0)
                e2 += e * e;
        }
        return e2 < r * r;
    }
    double radial = hypot(l[0], l[1]) - size[0];
    double axial = fabs(l[2]) - size[1];
    radial = radial > 0.0 ? radial : 0.0;
    axial = axial > 0.0 ? axial : 0.0;
    return radial * radial + axial * axial < r * r;
}

typedef int (*NodeTest)(const Model *m, int p, const double *w, double r);

static inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline void cross3(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* Triangle (box frame) vs box [-h, h]: separating axis test (Akenine-Moller). */
static int triangle_box(const double v[3][3], const double *h)
{
    double e[3][3], n[3];
    for (int k = 0; k < 3; ++k) {
        double lo = min2(v[0][k], min2(v[1][k], v[2][k])), hi = max2(v[0][k], max2(v[1][k], v[2][k]));
        if (lo > h[k] || hi < -h[k])
            return 0;
    }
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k)
            e[i][k] = v[(i + 1) % 3][k] - v[i][k];
    for (int i = 0; i < 3; ++i) {      /* edge i x box axis a */
        for (int a = 0; a < 3; ++a) {
            double axis[3] = {0, 0, 0}, unit[3] = {0, 0, 0};
            unit[a] = 1.0;
            cross3(e[i], unit, axis);
            double p0 = dot3(axis, v[0]), p1 = dot3(axis, v[1]), p2 = dot3(axis, v[2]);
            double lo = min2(p0, min2(p1, p2)), hi = max2(p0, max2(p1, p2));
            double r = h[0] * fabs(axis[0]) + h[1] * fabs(axis[1]) + h[2] * fabs(axis[2]);
            if (lo > r || hi < -r)
                return 0;
        }
    }
    cross3(e[0], e[1], n);  /* the triangle's plane against the box */
    double d = dot3(n, v[0]);
    double r = h[0] * fabs(n[0]) + h[1] * fabs(n[1]) + h[2] * fabs(n[2]);
    return fabs(d) <= r;
}

/* Squared distance from point c to triangle v (Ericson, closest point on triangle). */
static double triangle_point2(const double v[3][3], const double *c)
{
    double ab[3], ac[3], ap[3], q[3];
    for (int k = 0; k < 3; ++k) {
        ab[k] = v[1][k] - v[0][k];
        ac[k] = v[2][k] - v[0][k];
        ap[k] = c[k] - v[0][k];
    }
    double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    if (d1 <= 0 && d2 <= 0)
        return dist2(c, v[0]);
    double bp[3] = {c[0] - v[1][0], c[1] - v[1][1], c[2] - v[1][2]};
    double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    if (d3 >= 0 && d4 <= d3)
        return dist2(c, v[1]);
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double t = d1 / (d1 - d3);
        for (int k = 0; k < 3; ++k)
            q[k] = v[0][k] + t * ab[k];
        return dist2(c, q);
    }
    double cp[3] = {c[0] - v[2][0], c[1] - v[2][1], c[2] - v[2][2]};
    double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    if (d6 >= 0 && d5 <= d6)
        return dist2(c, v[2]);
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double t = d2 / (d2 - d6);
        for (int k = 0; k < 3; ++k)
            q[k] = v[0][k] + t * ac[k];
        return dist2(c, q);
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (int k = 0; k < 3; ++k)
            q[k] = v[1][k] + t * (v[2][k] - v[1][k]);
        return dist2(c, q);
    }
    double denom = 1.0 / (va + vb + vc), sv = vb * denom, sw = vc * denom;
    for (int k = 0; k < 3; ++k)
        q[k] = v[0][k] + ab[k] * sv + ac[k] * sw;
    return dist2(c, q);
}

static double segments2(const double *p1, const double *q1, const double *p2, const double *q2);

#define CYLINDER_EPS 1e-9 /* m: calls closer than this against a cylinder are left to FCL */

/* Triangle v (cylinder frame: axis z, |z| <= h, radius r) against the solid cylinder: 0 apart, 1 in
 * contact (a corner inside, or the axis through it), -1 undecided (FCL decides). The cylinder lies
 * within r of its axis segment, so a triangle farther than that from the segment is apart. */
static int triangle_cylinder(const double v[3][3], double r, double h)
{
    int above = 1, below = 1;
    for (int i = 0; i < 3; ++i) {
        above &= v[i][2] > h + CYLINDER_EPS;
        below &= v[i][2] < -h - CYLINDER_EPS;
    }
    if (above || below)
        return 0;
    double inner = r - CYLINDER_EPS;
    for (int i = 0; i < 3; ++i)
        if (fabs(v[i][2]) < h - CYLINDER_EPS && v[i][0] * v[i][0] + v[i][1] * v[i][1] < inner * inner)
            return 1;
    /* where the axis line meets the triangle's plane, if it does inside the triangle */
    double e1[3], e2[3], n[3];
    for (int k = 0; k < 3; ++k)
        e1[k] = v[1][k] - v[0][k], e2[k] = v[2][k] - v[0][k];
    cross3(e1, e2, n);
    if (fabs(n[2]) > 1e-12) {
        double z = dot3(n, v[0]) / n[2], x[3] = {0.0, 0.0, z};
        if (fabs(z) <= h + CYLINDER_EPS && triangle_point2(v, x) <= 1e-18)
            return fabs(z) < h - CYLINDER_EPS ? 1 : -1;
    }
    const double a[3] = {0.0, 0.0, -h}, b[3] = {0.0, 0.0, h};
    double d2 = min2(triangle_point2(v, a), triangle_point2(v, b));
    for (int i = 0; i < 3; ++i)
        d2 = min2(d2, segments2(a, b, v[i], v[(i + 1) % 3]));
    double outer = r + CYLINDER_EPS;
    return d2 > outer * outer ? 0 : -1;
}

/* Do the triangles of leaf n (placed by t in the part's own frame) come within `margin` of
 * primitive part p (box, sphere or cylinder)? 1: yes (a contact when margin is 0), 0: no, -1: a
 * triangle is undecided (a cylinder's). With a margin the part is grown by it along each axis,
 * which holds every point within the margin. */
static int leaf_triangles_touch(const Model *m, const double *t, int n, int p, double margin)
{
    const double *given = m->part_size + 3 * p;
    const double size[3] = {given[0] + margin, given[1] + margin, given[2] + margin};
    const double *tri = m->tri + 9L * m->node_tri_start[n];
    static const double centre[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < m->node_tri_count[n]; ++k, tri += 9) {
        double v[3][3];
        for (int i = 0; i < 3; ++i)
            place(t, tri + 3 * i, v[i]);
        if (m->part_kind[p] == MF_PART_CYLINDER) {
            int hit = triangle_cylinder(v, size[0], size[1]);
            if (hit)
                return hit; /* a contact, or undecided: FCL looks at the whole pair anyway */
            continue;
        }
        if (m->part_kind[p] == MF_PART_BOX ? triangle_box(v, size) : triangle_point2(v, centre) < size[0] * size[0])
            return 1;
    }
    return 0;
}

/* The cells of a grid level (`cell` wide, `shape` of them from `origin`) that the box of the sphere
 * (`local` in the grid's frame, radius r) meets: their index ranges into lo and hi, and their count
 * (0: none, the box lies beyond the grid). */
static inline long cells_met(const double *local, double r, const double *origin, double cell, const int32_t *shape,
                             long *lo, long *hi)
{
    long count = 1;
    for (int a = 0; a < 3; ++a) {
        double l = floor((local[a] - r - origin[a]) / cell), h = floor((local[a] + r - origin[a]) / cell);
        lo[a] = l < 0.0 ? 0 : (long)l;
        hi[a] = h >= (double)shape[a] ? shape[a] - 1 : (long)h;
        if (hi[a] < lo[a])
            return 0;
        count *= hi[a] - lo[a] + 1;
    }
    return count;
}

/* Does leaf n (placed by t; w its centre in the planning frame, r its radius grown by the margin)
 * come within `margin` of an occupied cell of grid part p, each cell taken as its box (grown by the
 * margin)? 0: no; 1: its sphere touches one and it has no triangles to tell (FCL decides); 2: a
 * triangle touches one (a contact when margin is 0: the cells are the voxels, on their lattice, and
 * FCL's octree test is a triangle-box test too); 3: only its sphere touches (grazed).
 * The coarser levels' cells are larger than the voxels; this makes the near misses certain. A
 * sphere wider than the grid's margin is left to FCL: a grid cropped to the robot's workspace holds
 * every voxel such a leaf can reach only up to that width. */
static int leaf_touches_cells(const Model *m, const double *t, int n, int p, const double *w, double r, double margin)
{
    enum { MAX_CELLS = 512 }; /* a leaf is millimetres to centimetres wide: more is left to FCL */
    const int g = m->part_root[p];
    const double *pose = m->part_pose + 12 * p; /* planning frame <- grid frame */
    const double *origin = m->grid_origin + 3 * g;
    const int32_t *shape = m->grid_shape + 3 * g;
    const double cell = m->grid_cell[g], half = 0.5 * cell;
    if (r > m->grid_margin[g])
        return 1; /* a grid cropped to the workspace may leave out voxels that reach */
    double local[3];
    unplace(pose, w, local);
    long lo[3], hi[3];
    const long cells = cells_met(local, r, origin, cell, shape, lo, hi);
    if (!cells)
        return 0; /* beyond the grid: nothing is occupied there */
    if (cells > MAX_CELLS)
        return 1;
    const int check_triangles = m->node_tri_count[n] > 0;
    const uint8_t *occupied = m->grid_occ[g * MF_GRID_LEVELS]; /* level 0: the voxels */
    int grazed = 0;
    for (long i = lo[0]; i <= hi[0]; ++i)
        for (long j = lo[1]; j <= hi[1]; ++j)
            for (long k = lo[2]; k <= hi[2]; ++k) {
                if (!occupied[(i * shape[1] + j) * shape[2] + k])
                    continue;
                const double c[3] = {origin[0] + ((double)i + 0.5) * cell, origin[1] + ((double)j + 0.5) * cell,
                                     origin[2] + ((double)k + 0.5) * cell};
                double out2 = 0.0;
                for (int a = 0; a < 3; ++a) {
                    double gap = fabs(local[a] - c[a]) - half;
                    out2 += gap > 0.0 ? gap * gap : 0.0;
                }
                if (out2 > r * r)
                    continue;
                if (!check_triangles)
                    return 1;
                const double size[3] = {half + margin, half + margin, half + margin};
                const double *tri = m->tri + 9L * m->node_tri_start[n];
                for (int q = 0; q < m->node_tri_count[n]; ++q, tri += 9) {
                    double v[3][3];
                    for (int e = 0; e < 3; ++e) { /* into the cell's frame: grid axes, centred */
                        double x[3];
                        place(t, tri + 3 * e, x);
                        unplace(pose, x, v[e]);
                        for (int a = 0; a < 3; ++a)
                            v[e][a] -= c[a];
                    }
                    if (triangle_box(v, size))
                        return 2;
                }
                grazed = 1;
            }
    return grazed ? 3 : 0;
}

/* Does the tree (placed by t: in the planning frame for a grid, in the part's own frame for a
 * primitive) come within `margin` of part p, by the node test `touches`? 0: no; 1:
 * a leaf does (FCL decides); 2: a mesh leaf's triangle does (a contact when margin is 0); 3: no, but
 * a leaf did and only its triangles cleared the part by the margin (the body grazes it). */
static inline __attribute__((always_inline)) int tree_touches(const Model *m, const double *t, int root,
                                                              double margin, int p, NodeTest touches)
{
    int stack[STACK];
    int top = 0, grazed = 0;
    int exact = primitive_part(m, p);
    stack[top++] = root;
    while (top) {
        int n = stack[--top];
        double w[3];
        place(t, m->node_c + 3 * n, w);
        if (!touches(m, p, w, m->node_r[n] + margin))
            continue;
        if (m->node_l[n] < 0) {
            if (m->part_kind[p] == MF_PART_GRID) { /* the grid's bound was loose: the occupied cells decide */
                int hit = leaf_touches_cells(m, t, n, p, w, m->node_r[n] + margin, margin);
                if (hit == 1 || hit == 2)
                    return hit;
                grazed |= hit == 3;
                continue;
            }
            if (!exact || m->node_tri_count[n] == 0)
                return 1;
            int hit = leaf_triangles_touch(m, t, n, p, margin);
            if (hit)
                return hit > 0 ? 2 : 1;
            grazed = 1;
            continue; /* its triangles are clear of the primitive: so is the leaf */
        }
        if (top + 2 > STACK)
            return 1; /* conservative: too deep to follow */
        stack[top++] = m->node_l[n];
        stack[top++] = m->node_rt[n];
    }
    return grazed ? 3 : 0;
}

/* out = inverse(a) @ b for rigid 3x4 transforms (a's rotation is orthonormal) */
static void relative(const double *a, const double *b, double *out)
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 4; ++j)
            out[4 * i + j] = a[i] * b[j] + a[4 + i] * b[4 + j] + a[8 + i] * b[8 + j];
        out[4 * i + 3] -= a[i] * a[3] + a[4 + i] * a[7] + a[8 + i] * a[11];
    }
}

#define TRI_EPS 1e-10 /* m: closer calls than this are left to FCL */

/* The interval that triangle v (signed distances `dist` to the other plane, none zero) covers
 * on the planes' intersection line of direction d. */
static void line_interval(const double v[3][3], const double *dist, const double *d, double *lo, double *hi)
{
    int k = (dist[0] > 0) == (dist[1] > 0) ? 2 : (dist[0] > 0) == (dist[2] > 0) ? 1 : 0; /* the lone vertex */
    double pk = dot3(d, v[k]), t[2];
    for (int i = 0, n = 0; i < 3; ++i) {
        if (i == k)
            continue;
        double pi = dot3(d, v[i]);
        t[n++] = pi + (pk - pi) * dist[i] / (dist[i] - dist[k]);
    }
    *lo = min2(t[0], t[1]);
    *hi = max2(t[0], t[1]);
}

/* Signed distances of triangle b's vertices to the plane of triangle a: 0 when b is clear
 * of the plane, 1 when it crosses it, -1 when a vertex is within TRI_EPS (or a is degenerate). */
static int plane_side(const double a[3][3], const double b[3][3], double *n, double *dist)
{
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) {
        e1[k] = a[1][k] - a[0][k];
        e2[k] = a[2][k] - a[0][k];
    }
    cross3(e1, e2, n);
    double len = sqrt(dot3(n, n));
    if (len < 1e-18)
        return -1;
    int above = 0, below = 0;
    for (int i = 0; i < 3; ++i) {
        double r[3] = {b[i][0] - a[0][0], b[i][1] - a[0][1], b[i][2] - a[0][2]};
        dist[i] = dot3(n, r) / len;
        above += dist[i] > TRI_EPS;
        below += dist[i] < -TRI_EPS;
    }
    if (above == 3 || below == 3)
        return 0;
    return above + below == 3 ? 1 : -1;
}

/* Do triangles a and b intersect (Moller's interval test)? 1 yes, 0 no, -1 too close to tell. */
static int tri_tri(const double a[3][3], const double b[3][3])
{
    double na[3], nb[3], da[3], db[3], d[3];
    int side = plane_side(a, b, na, db);
    if (side <= 0)
        return side;
    side = plane_side(b, a, nb, da);
    if (side <= 0)
        return side;
    cross3(na, nb, d);
    double len = sqrt(dot3(d, d));
    if (len < 1e-12 * sqrt(dot3(na, na) * dot3(nb, nb)))
        return -1; /* nearly coplanar */
    for (int k = 0; k < 3; ++k)
        d[k] /= len;
    double a0, a1, b0, b1;
    line_interval(a, da, d, &a0, &a1);
    line_interval(b, db, d, &b0, &b1);
    if (a1 < b0 - TRI_EPS || b1 < a0 - TRI_EPS)
        return 0;
    if (a1 > b0 + TRI_EPS && b1 > a0 + TRI_EPS)
        return 1;
    return -1;
}

/* Are triangles a and b more than `margin` apart? Disjoint triangles are closest at a vertex of one
 * against the other or at two edges; too close to tell is not apart. */
static int triangles_apart(const double a[3][3], const double b[3][3], double margin)
{
    if (tri_tri(a, b) != 0)
        return 0;
    const double m2 = margin * margin;
    for (int i = 0; i < 3; ++i)
        if (triangle_point2(b, a[i]) <= m2 || triangle_point2(a, b[i]) <= m2)
            return 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (segments2(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]) <= m2)
                return 0;
    return 1;
}

/* The triangles of leaf a (placed into b's frame by rel) against those of leaf b, within `margin`:
 * 2 a pair intersects (a contact, in *witness; without a margin only), 1 undecided (budget spent,
 * too close to tell, or a pair within the margin), 0 every pair is farther apart than the margin.
 * Each triangle placed and each triangle pair tested costs one unit of the budget. */
static int leaves_triangles(const Model *m, const double *rel, int a, int b, double margin, int *budget,
                            int64_t *witness)
{
    int na = m->node_tri_count[a], nb = m->node_tri_count[b];
    if ((*budget -= na) < 0)
        return 1;
    const double *cb = m->node_c + 3 * b, rb = m->node_r[b];
    const double *ta = m->tri + 9L * m->node_tri_start[a];
    const double *tb0 = m->tri + 9L * m->node_tri_start[b];
    for (int i = 0; i < na; ++i, ta += 9) {
        double va[3][3], lo[3], hi[3];
        for (int v = 0; v < 3; ++v)
            place(rel, ta + 3 * v, va[v]);
        for (int k = 0; k < 3; ++k) { /* the triangle's box, grown by the margin */
            lo[k] = min2(va[0][k], min2(va[1][k], va[2][k])) - margin;
            hi[k] = max2(va[0][k], max2(va[1][k], va[2][k])) + margin;
            if (lo[k] > cb[k] + rb || hi[k] < cb[k] - rb)
                goto next; /* this triangle is clear of leaf b's sphere */
        }
        const double *tb = tb0;
        for (int j = 0; j < nb; ++j, tb += 9) {
            const double(*vb)[3] = (const double(*)[3])tb;
            int apart = 0;
            for (int k = 0; k < 3 && !apart; ++k)
                apart = min2(vb[0][k], min2(vb[1][k], vb[2][k])) > hi[k] || max2(vb[0][k], max2(vb[1][k], vb[2][k])) < lo[k];
            if (apart)
                continue;
            if (--*budget < 0)
                return 1;
            if (margin > 0.0) {
                if (!triangles_apart((const double(*)[3])va, vb, margin))
                    return 1;
                continue;
            }
            int hit = tri_tri((const double(*)[3])va, vb);
            if (hit > 0) {
                *witness = ((int64_t)(m->node_tri_start[a] + i) << 32) | (m->node_tri_start[b] + j);
                return 2;
            }
            if (hit)
                return 1;
        }
    next:;
    }
    return 0;
}

/* Does tree ra (placed by ta) come within `margin` of tree rb (placed by tb)? 0: no; 1: leaves do
 * (FCL decides); 2: two mesh leaves' triangles intersect (a contact, stored in *witness; without a
 * margin only); 3: no, but leaves did and only their triangles cleared them by the margin. Mesh
 * leaves are decided by their triangles while `budget` lasts. */
static int trees_touch(const Model *m, const double *ta, int ra, const double *tb, int rb, double margin, int budget,
                       int64_t *witness)
{
    int stack[2 * STACK];
    int top = 0, grazed = 0;
    double rel[12];
    relative(tb, ta, rel); /* a's nodes in b's frame */
    stack[top++] = ra;
    stack[top++] = rb;
    while (top) {
        int b = stack[--top];
        int a = stack[--top];
        double wa[3];
        place(rel, m->node_c + 3 * a, wa);
        double reach = m->node_r[a] + m->node_r[b] + margin;
        if (dist2(wa, m->node_c + 3 * b) >= reach * reach)
            continue;
        int leaf_a = m->node_l[a] < 0, leaf_b = m->node_l[b] < 0;
        if (leaf_a && leaf_b) {
            if (!m->node_tri_count[a] || !m->node_tri_count[b])
                return 1;
            int hit = leaves_triangles(m, rel, a, b, margin, &budget, witness);
            if (hit)
                return hit;
            grazed = 1;
            continue; /* their triangles are apart: so are the leaves */
        }
        if (top + 4 > 2 * STACK)
            return 1;
        if (leaf_b || (!leaf_a && m->node_r[a] >= m->node_r[b])) {
            stack[top++] = m->node_l[a]; stack[top++] = b;
            stack[top++] = m->node_rt[a]; stack[top++] = b;
        } else {
            stack[top++] = a; stack[top++] = m->node_l[b];
            stack[top++] = a; stack[top++] = m->node_rt[b];
        }
    }
    return grazed ? 3 : 0;
}

/* May the sphere (w in the planning frame, radius r) touch an occupied cell of grid part p? It reads
 * the coarsest level whose cells are at least r wide (at most 3 x 3 x 3 of them meet the sphere's
 * box), each cell taken as its box: 0 only when none of them meets the sphere. */
static inline int sphere_touches_grid(const Model *m, int p, const double *w, double r)
{
    const int g = m->part_root[p];
    if (r > m->grid_margin[g])
        return 1; /* a grid cropped to the workspace may leave out voxels that reach */
    double local[3];
    unplace(m->part_pose + 12 * p, w, local);
    const double *origin = m->grid_origin + 3 * g;
    double cell = m->grid_cell[g];
    int level = 0;
    while (level + 1 < m->grid_levels[g] && cell < r) {
        cell *= 2.0;
        ++level;
    }
    const int32_t *shape = m->grid_level_shape + 3 * (g * MF_GRID_LEVELS + level);
    const uint8_t *occupied = m->grid_occ[g * MF_GRID_LEVELS + level];
    long lo[3], hi[3];
    if (!cells_met(local, r, origin, cell, shape, lo, hi))
        return 0; /* beyond the grid: nothing is occupied there */
    const double half = 0.5 * cell, reach2 = (r + 1e-9) * (r + 1e-9);
    for (long i = lo[0]; i <= hi[0]; ++i)
        for (long j = lo[1]; j <= hi[1]; ++j)
            for (long k = lo[2]; k <= hi[2]; ++k) {
                if (!occupied[(i * shape[1] + j) * shape[2] + k])
                    continue;
                const long idx[3] = {i, j, k};
                double out2 = 0.0;
                for (int a = 0; a < 3; ++a) {
                    double gap = fabs(local[a] - (origin[a] + ((double)idx[a] + 0.5) * cell)) - half;
                    out2 += gap > 0.0 ? gap * gap : 0.0;
                }
                if (out2 <= reach2)
                    return 1;
            }
    return 0;
}

static const double IDENTITY[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};

static inline double clamp01(double x) { return x < 0.0 ? 0.0 : x > 1.0 ? 1.0 : x; }

/* Squared distance between segments p1-q1 and p2-q2 (Ericson, Real-Time Collision Detection 5.1.9). */
static double segments2(const double *p1, const double *q1, const double *p2, const double *q2)
{
    double d1[3], d2[3], r[3], c1[3], c2[3];
    for (int k = 0; k < 3; ++k) {
        d1[k] = q1[k] - p1[k];
        d2[k] = q2[k] - p2[k];
        r[k] = p1[k] - p2[k];
    }
    double a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r), s = 0.0, t = 0.0;
    if (a > 1e-18 || e > 1e-18) {
        if (a <= 1e-18) {
            t = clamp01(f / e);
        } else {
            double c = dot3(d1, r);
            if (e <= 1e-18) {
                s = clamp01(-c / a);
            } else {
                double b = dot3(d1, d2), denom = a * e - b * b;
                s = denom > 1e-18 ? clamp01((b * f - c * e) / denom) : 0.0;
                t = (b * s + f) / e;
                if (t < 0.0) {
                    t = 0.0;
                    s = clamp01(-c / a);
                } else if (t > 1.0) {
                    t = 1.0;
                    s = clamp01((b - c) / a);
                }
            }
        }
    }
    for (int k = 0; k < 3; ++k) {
        c1[k] = p1[k] + d1[k] * s;
        c2[k] = p2[k] + d2[k] * t;
    }
    return dist2(c1, c2);
}

/* Squared distance from point c to segment p-q. */
static double point_segment2(const double *c, const double *p, const double *q)
{
    double d[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, r[3] = {c[0] - p[0], c[1] - p[1], c[2] - p[2]};
    double len2 = dot3(d, d), t = len2 > 1e-18 ? clamp01(dot3(r, d) / len2) : 0.0;
    double x[3] = {p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]};
    return dist2(c, x);
}

/* Are capsules (segment ends a[0..5], radius ra) and (b, rb) farther apart than margin? */
static inline int capsules_apart(const double *a, double ra, const double *b, double rb, double margin)
{
    double reach = ra + rb + margin + 1e-9;
    return segments2(a, a + 3, b, b + 3) >= reach * reach;
}

/* Do the triangles of witness w (of trees placed by ta and tb) intersect? */
static int witness_holds(const Model *m, const double *ta, const double *tb, int64_t w)
{
    if (w < 0)
        return 0;
    long ia = (long)(w >> 32), ib = (long)(w & 0xffffffff);
    double rel[12], va[3][3];
    relative(tb, ta, rel);
    for (int v = 0; v < 3; ++v)
        place(rel, m->tri + 9 * ia + 3 * v, va[v]);
    return tri_tri((const double(*)[3])va, (const double(*)[3])(m->tri + 9 * ib)) > 0;
}

/* TABLE_SUB and TABLE_LEVELS come from the build flags (pair_tables.py defines the layout) */

/* A lower bound of the distance of the pair of table `k` at configuration q (-inf without a
 * table); witness[] gets the (global) contact witnesses of the nearest node of each level,
 * deepest first, or -1. */
static double table_clearance(const Model *m, int k, const double *q, int64_t witness[TABLE_LEVELS])
{
    for (int i = 0; i < TABLE_LEVELS; ++i)
        witness[i] = -1;
    if (k < 0)
        return -INFINITY;
    int n = m->table_count[k], size = m->table_size[k];
    long entry = 0;
    double u[2], scale = m->table_step[k], loss = 0.0;
    for (int i = 0; i < n; ++i) {
        double f = (q[m->table_joints[2 * k + i]] - m->table_lower[2 * k + i]) / scale;
        double nearest = floor(f + 0.5);
        long cell = (long)fmod(nearest, (double)size);
        if (cell < 0)
            cell += size;
        entry = entry * size + cell;
        u[i] = f - nearest; /* in [-0.5, 0.5): offset from the node, in cells of the level */
        loss += m->table_levers[2 * k + i] * scale * fabs(u[i]);
    }
    const float *const *distance = m->table_distance + (long)k * TABLE_LEVELS;
    const int32_t *const *child = m->table_child + (long)k * TABLE_LEVELS;
    const int64_t *const *witnesses = m->table_witness + (long)k * TABLE_LEVELS;
    int64_t found[TABLE_LEVELS];
    double clear = (double)distance[0][entry] - loss;
    found[0] = witnesses[0][entry];
    int levels = 1;
    long subs = 1;
    for (int i = 0; i < n; ++i)
        subs *= TABLE_SUB;
    for (long row = child[0][entry]; row >= 0 && levels < TABLE_LEVELS; ++levels) {
        scale /= TABLE_SUB;
        long sub = 0;
        loss = 0.0;
        for (int i = 0; i < n; ++i) {
            int c = (int)floor((u[i] + 0.5) * TABLE_SUB);
            c = c < 0 ? 0 : c >= TABLE_SUB ? TABLE_SUB - 1 : c;
            u[i] = (u[i] + 0.5) * TABLE_SUB - c - 0.5;
            sub = sub * TABLE_SUB + c;
            loss += m->table_levers[2 * k + i] * scale * fabs(u[i]);
        }
        entry = row * subs + sub;
        clear = max2(clear, (double)distance[levels][entry] - loss);
        found[levels] = witnesses[levels][entry];
        row = child[levels][entry];
    }
    if (clear > 0.0)
        return clear;
    for (int i = 0; i < levels; ++i) {
        int64_t w = found[levels - 1 - i];
        witness[i] = w < 0 ? -1 : (((w >> 32) + m->table_tri_a[k]) << 32) | ((w & 0xffffffff) + m->table_tri_b[k]);
    }
    return clear;
}

/* Does one of the table witnesses hold for the trees placed by ta and tb? */
static int some_witness_holds(const Model *m, const double *ta, const double *tb, const int64_t witness[TABLE_LEVELS])
{
    for (int i = 0; i < TABLE_LEVELS; ++i)
        if (witness_holds(m, ta, tb, witness[i]))
            return 1;
    return 0;
}

/* Margins of a check (either may be NULL: zero): a state is certified when every checked pair is
 * farther apart than its margin, and near contact when it is not. With `step` (the joint step to
 * a neighbouring sample, signed), a body near something takes the state's own margin where it is
 * smaller (`state_margin`). */
typedef struct {
    const double *body; /* B: each body against the obstacles */
    const double *pair; /* n_pairs: each body pair */
    const double *step; /* dof, or NULL: the margins as given */
} Margins;

/* The velocity v of the points p0, p1, p2 and the angular velocity w of the body moved by
 * joint `to` and those above it up to `stop` (not included; -1: all) at state frames f, for the
 * joint velocities `step` (as v += step_k u_k x (p - o_k) for a revolute joint k of axis u_k
 * through o_k, v += step_k u_k for a prismatic one). */
static void body_twist(const Model *m, const double *f, const double *step, int to, int stop, const double *p[3],
                       double v[3][3], double *w)
{
    memset(v, 0, sizeof(double) * 9);
    w[0] = w[1] = w[2] = 0.0;
    for (int k = to; k != stop && k >= 0; k = m->parent[k]) {
        const double *t = f + 12 * k, *axis = m->axis + 3 * k;
        double u[3];
        for (int i = 0; i < 3; ++i)
            u[i] = step[k] * (t[4 * i] * axis[0] + t[4 * i + 1] * axis[1] + t[4 * i + 2] * axis[2]);
        if (m->prismatic[k]) {
            for (int j = 0; j < 3; ++j)
                for (int i = 0; i < 3; ++i)
                    v[j][i] += u[i];
            continue;
        }
        for (int j = 0; j < 3; ++j) {
            double d[3] = {p[j][0] - t[3], p[j][1] - t[7], p[j][2] - t[11]}, x[3];
            cross3(u, d, x);
            for (int i = 0; i < 3; ++i)
                v[j][i] += x[i];
        }
        for (int i = 0; i < 3; ++i)
            w[i] += u[i];
    }
}

/* How far half of the joint step `step` can move body b (capsule ends c, root sphere centred at
 * w; at state frames f) by joint `to` and those above it up to `stop` (not included): all those
 * upstream of it (stop -1, against obstacles), or those between a pair's bodies (the outer one,
 * relative to the inner one). `global` is that
 * bound for the arm stretched out (the Model's levers: half of M = sum |step_k| lever_k), which
 * holds everywhere. Here the body's velocity field is v(p) = v(e) + w x (p - e), so its points
 * move at most V0 = max |v| over the capsule's ends plus |w| times its radius (or over the root
 * sphere's centre plus its radius), the joints' motions adding as vectors. Over the motion a
 * joint's column of the Jacobian turns with the axes upstream of it (by at most s S, S the
 * revolute steps) and the point moves in its parent's frame (by at most s M), so the speed stays
 * below V0 + 2 s S M and the half step moves the body at most V0 / 2 + S M / 4, at most `global`. */
static double state_margin(const Model *m, const double *f, int b, const double *c, const double *w,
                           const double *step, int to, int stop, double global)
{
    const double *p[3] = {c, c + 3, w};
    double v[3][3], omega[3], s = 0.0;
    body_twist(m, f, step, to, stop, p, v, omega);
    for (int k = to; k != stop && k >= 0; k = m->parent[k])
        s += m->prismatic[k] ? 0.0 : fabs(step[k]);
    double turn = sqrt(dot3(omega, omega));
    double capsule = sqrt(max2(dot3(v[0], v[0]), dot3(v[1], v[1]))) + turn * m->body_capsule[7 * b + 6];
    double sphere = sqrt(dot3(v[2], v[2])) + turn * m->node_r[m->body_root[b]];
    return min2(global, (0.5 * min2(capsule, sphere) + 0.5 * s * global) * (1.0 + 1e-9));
}

/* Half of what the joint step `step` can move something whose lever arms (the arm stretched out)
 * are `lever` (dof): the margin that holds at every state. */
static double stretched_margin(const double *lever, const double *step, int dof)
{
    double sum = 0.0;
    for (int k = 0; k < dof; ++k)
        sum += lever[k] * fabs(step[k]);
    return 0.5 * sum;
}

/* `state_margin` of body pair p: the outer body's motion relative to the inner one, by the joints
 * between them; bodies on two branches (two arms of one group): each one's motion relative to the
 * joint above both, added (capsule: every body's capsule ends at state frames f). */
static double pair_state_margin(const Model *m, int p, const double *f, const double *capsule, const double *step,
                                double global)
{
    int a = m->pair_a[p], b = m->pair_b[p];
    int top = common_above(m, m->body_joint[a], m->body_joint[b]);
    double sum = 0.0;
    for (int side = 0; side < 2; ++side) {
        int body = side ? b : a, joint = m->body_joint[body];
        if (joint == top)
            continue; /* the inner body of a chain: the outer one's motion is the relative one */
        double w[3];
        place(f + 12 * joint, m->node_c + 3 * m->body_root[body], w);
        sum += state_margin(m, f, body, capsule + 6 * body, w, step, joint, top, global);
    }
    return min2(global, sum);
}

/* Does a test at `margin`, answering as trees_touch does, certify its pair farther apart than the
 * margin? (Without a margin, leaves that touched leave the pair free but not certified.) */
static inline int certified(int hit, double margin) { return hit == 0 || (hit == 3 && margin > 0.0); }

/* triangle pairs the outlying leaves of a sweep table's pair test per leaf before FCL decides */
#define RESIDUAL_BUDGET 256

/* Do the outlying leaves of pair p's outer body (left out of its table's sweep) come within
 * `margin` of the inner body's tree? Answers as trees_touch; 0 without a look when the table's
 * clearance `clear` keeps them farther than the margin. */
static int residual_touches(const Model *m, int p, const double *ta, const double *tb, double clear, double margin)
{
    int count = m->pair_residual_count[p];
    if (!count || clear > m->pair_residual_reach[p] + margin)
        return 0;
    int in_b = m->pair_residual_in_b[p];
    const double *inner_t = in_b ? ta : tb, *outer_t = in_b ? tb : ta;
    int inner_root = m->body_root[in_b ? m->pair_a[p] : m->pair_b[p]];
    const int32_t *node = m->residual_node + m->pair_residual_start[p];
    int64_t found;
    int grazed = 0;
    for (int k = 0; k < count; ++k) {
        int hit = trees_touch(m, inner_t, inner_root, outer_t, node[k], margin, RESIDUAL_BUDGET, &found);
        if (hit == 1 || hit == 2)
            return hit;
        grazed |= hit == 3;
    }
    return grazed ? 3 : 0;
}

/* Body b's tree (placed by t; by `local` in a primitive part's own frame, one transform per node,
 * not two) against obstacle part p, within `margin` (as trees_touch answers). */
static int body_part_touches(const Model *m, int b, const double *t, const double *local, int p, double margin)
{
    int64_t found; /* contact witnesses found on the way are not needed here */
    int root = m->body_root[b], kind = m->part_kind[p];
    if (kind == MF_PART_TREE)
        return trees_touch(m, t, root, IDENTITY, m->part_root[p], margin, m->tri_budget, &found);
    if (kind == MF_PART_GRID)
        return tree_touches(m, t, root, margin, p, sphere_touches_grid);
    return tree_touches(m, local, root, margin, p, sphere_touches_part);
}

/* Does a probe of body b (a vertex of its mesh; `local` places the body in the box's frame) lie
 * inside box part p? Then its surface enters the solid box: a contact for certain, found without a
 * descent. */
static int probe_in_box(const Model *m, int b, const double *local, int p)
{
    int count = m->body_probe_count[b];
    if (!count)
        return 0;
    const double *size = m->part_size + 3 * p, *probe = m->probe + 3L * m->body_probe_start[b];
    for (int k = 0; k < count; ++k, probe += 3) {
        double x[3];
        place(local, probe, x);
        if (fabs(x[0]) < size[0] - 1e-9 && fabs(x[1]) < size[1] - 1e-9 && fabs(x[2]) < size[2] - 1e-9)
            return 1;
    }
    return 0;
}

/* Body pair p within `margin` (as trees_touch answers), given its table's clearance `clear`
 * (-inf without one): beyond the margin the table clears its sweep, leaving the outlying leaves. */
static int body_pair_touches(const Model *m, int p, const double *ta, const double *tb, double clear, double margin)
{
    if (clear > margin)
        return residual_touches(m, p, ta, tb, clear, margin);
    int64_t found; /* contact witnesses found on the way are not needed here */
    return trees_touch(m, ta, m->body_root[m->pair_a[p]], tb, m->body_root[m->pair_b[p]], margin, m->tri_budget,
                       &found);
}

/* The squared distance of segment a-b (in the box's frame) to the solid box [-h, h], or some value
 * <= `stop` once it is known to be (0: exact). It is a quadratic of t within each interval of the
 * segment that no face plane crosses: its minimum over each such interval, exactly. */
static __attribute__((noinline)) double segment_box_distance2(const double *a, const double *b, const double *h,
                                                              double stop)
{
    double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, t[8] = {0.0, 1.0}, best = INFINITY;
    int n = 2;
    for (int j = 0; j < 3; ++j)
        for (int s = -1; s <= 1 && d[j] != 0.0; s += 2) {
            double x = (s * h[j] - a[j]) / d[j];
            if (x > 0.0 && x < 1.0)
                t[n++] = x;
        }
    for (int i = 1; i < n; ++i) /* insertion sort: at most 8 */
        for (int k = i; k > 0 && t[k] < t[k - 1]; --k) {
            double x = t[k]; t[k] = t[k - 1]; t[k - 1] = x;
        }
    for (int i = 0; i + 1 < n && best > stop; ++i) {
        double mid = 0.5 * (t[i] + t[i + 1]), side[3], num = 0.0, den = 0.0;
        int out[3];
        for (int j = 0; j < 3; ++j) { /* which face's plane (if any) each axis measures to here */
            double x = a[j] + mid * d[j];
            out[j] = x > h[j] || x < -h[j];
            side[j] = x > h[j] ? h[j] : -h[j];
            if (out[j]) {
                num += d[j] * (side[j] - a[j]);
                den += d[j] * d[j];
            }
        }
        double at = den > 0.0 ? min2(max2(num / den, t[i]), t[i + 1]) : t[i], f = 0.0;
        for (int j = 0; j < 3; ++j)
            if (out[j]) {
                double e = a[j] + at * d[j] - side[j];
                f += e * e;
            }
        best = min2(best, f);
    }
    return best;
}

/* The segment c - c + 3 (planning frame) in part p's own frame, into l */
static inline void segment_in_part(const Model *m, int p, const double *c, double l[2][3])
{
    const double *t = m->part_pose + 12 * p;
    unplace(t, c, l[0]);
    unplace(t, c + 3, l[1]);
}

/* Is the capsule (segment ends c, c + 3; radius r) farther than r from box part p? (The walls of
 * a cage or a shelf: a link beside a wall, or past its edge, is cleared without a look at its tree.) */
static inline int capsule_off_box(const Model *m, int p, const double *c, double r)
{
    double l[2][3];
    segment_in_part(m, p, c, l);
    const double *size = m->part_size + 3 * p;
    for (int k = 0; k < 3; ++k) { /* beyond one face plane: the common case, and the cheap one */
        double reach = size[k] + r;
        if ((l[0][k] > reach && l[1][k] > reach) || (l[0][k] < -reach && l[1][k] < -reach))
            return 1;
    }
    return segment_box_distance2(l[0], l[1], size, r * r) > r * r;
}

/* A lower bound of the distance of a group (its sphere placed at `sphere`, its capsule's segment
 * at `hull`, radius `radius`: < 0 none) to part p: the sphere's, and for a box the capsule's where
 * the sphere does not clear it. */
static double group_part_gap(const Model *m, int p, const double *sphere, const double *hull, double radius)
{
    const double *bound = m->part_bound + 4 * p;
    double gap = sqrt(dist2(sphere, bound)) - sphere[3] - bound[3];
    if (gap > 0.0 || radius < 0.0 || m->part_kind[p] != MF_PART_BOX)
        return gap;
    double l[2][3];
    segment_in_part(m, p, hull, l);
    return max2(gap, sqrt(segment_box_distance2(l[0], l[1], m->part_size + 3 * p, 0.0)) - radius);
}

/* Do body b's bounds (its group's sphere, `gap` away: -inf without one; its root's sphere, centred
 * at w; its capsule c) clear part p by more than `margin`? */
static inline int body_bounds_apart(const Model *m, int b, int p, const double *w, const double *c, double gap,
                                    double margin)
{
    if (gap > margin)
        return 1;
    const double *bound = m->part_bound + 4 * p;
    double r = m->node_r[m->body_root[b]] + bound[3] + margin;
    if (dist2(w, bound) >= r * r)
        return 1;
    double radius = m->body_capsule[7 * b + 6];
    r = radius + bound[3] + margin + 1e-9;
    if (point_segment2(bound, c, c + 3) >= r * r)
        return 1;
    return m->part_kind[p] == MF_PART_BOX && capsule_off_box(m, p, c, radius + margin + 1e-9);
}

/* Do the bounds of bodies a and b (b's group's sphere, `gap` away: -inf without one; their capsules,
 * ends at capsule + 6 x body) keep them farther apart than `margin`? */
static inline int pair_bounds_apart(const Model *m, int a, int b, const double *capsule, double gap, double margin)
{
    return gap > margin || capsules_apart(capsule + 6 * a, m->body_capsule[7 * a + 6], capsule + 6 * b,
                                          m->body_capsule[7 * b + 6], margin);
}

/* a body / part test that passed every cheap test of `check_state`, its tree's descent to come */
typedef struct {
    int b, p;
    double gap, clear, margin; /* as check_state found them: group gap, table clearance, margin */
    double local[12];          /* the body in a primitive part's frame */
} Pending;

/* the descents a state keeps before it makes them (more: the first ones are made then) */
#define PENDING 128

/* The descents of `pending` (in order; one body's tests together): suspect rows appended to rows
 * (*count of them), *near set where one is not certified; 1 for a certain contact. `touched`
 * (n_obstacles) holds the obstacles decided for body *body, kept from one call to the next. */
static int descend(const Model *m, const double *f, const double *capsule, const Pending *pending, int n,
                   uint8_t *touched, int *body, int *count, int32_t *rows, uint8_t *near)
{
    for (int k = 0; k < n; ++k) {
        const Pending *e = pending + k;
        int b = e->b, p = e->p, o = m->part_owner[p];
        if (b != *body) {
            memset(touched, 0, m->n_obstacles);
            *body = b;
        }
        if (touched[o])
            continue;
        const double *t = f + 12 * m->body_joint[b], *local = e->local;
        double margin = e->margin;
        int hit = body_part_touches(m, b, t, local, p, margin);
        if (certified(hit, margin))
            continue;
        if (margin > 0.0) { /* free or not, at zero (a positive table clearance, or the bounds, say free) */
            double w[3];
            place(t, m->node_c + 3 * m->body_root[b], w);
            hit = e->clear > 0.0 || body_bounds_apart(m, b, p, w, capsule + 6 * b, e->gap, 0.0)
                      ? 0
                      : body_part_touches(m, b, t, local, p, 0.0);
        }
        if (hit == 2)
            return 1; /* a certain contact: the state is in collision */
        *near = 1;
        if (hit == 0 || hit == 3) {
            touched[o] = e->clear > 0.0;
            continue;
        }
        touched[o] = 1;
        int32_t *row = rows + 3 * (*count)++;
        row[0] = b; row[1] = o; row[2] = 0;
    }
    return 0;
}

/* One state: its joint frames into f, its suspect rows (body, other, other_is_body) into rows;
 * returns the row count (at most n_bodies * n_obstacles + n_pairs), or -1 for a certain contact.
 * *near is set when the state is not certified at g's margins: some pair may be closer (a suspect
 * that FCL decides is near too). */
static int check_state(const Model *m, const double *q, const Margins *g, double *f, int32_t *rows, uint8_t *near)
{
    int count = 0;
    uint8_t touched[m->n_obstacles > 0 ? m->n_obstacles : 1]; /* each pair is decided once */
    double capsule[m->n_bodies > 0 ? 6 * m->n_bodies : 1];         /* segment ends in the planning frame */
    *near = 0;
    forward(m, q, f);
    for (int b = 0; b < m->n_bodies; ++b) {
        const double *t = f + 12 * m->body_joint[b], *c = m->body_capsule + 7 * b;
        place(t, c, capsule + 6 * b);
        place(t, c + 3, capsule + 6 * b + 3);
    }
    /* group spheres and capsules, and their gaps to parts / bodies (NAN: not yet measured) */
    int groups = m->n_groups;
    double sphere[groups > 0 ? 4 * groups : 1], hull[groups > 0 ? 6 * groups : 1];
    double part_gap[groups > 0 ? groups * m->n_parts : 1], body_gap[groups > 0 ? groups * m->n_bodies : 1];
    for (int k = 0; k < groups; ++k) {
        const double *t = f + 12 * m->group_joint[k];
        place(t, m->group_sphere + 4 * k, sphere + 4 * k);
        sphere[4 * k + 3] = m->group_sphere[4 * k + 3];
        if (m->group_capsule[7 * k + 6] >= 0.0) { /* groups without a capsule never read theirs */
            place(t, m->group_capsule + 7 * k, hull + 6 * k);
            place(t, m->group_capsule + 7 * k + 3, hull + 6 * k + 3);
        }
    }
    for (int k = 0; k < groups * m->n_parts; ++k)
        part_gap[k] = NAN;
    for (int k = 0; k < groups * m->n_bodies; ++k)
        body_gap[k] = NAN;
    /* the bodies from the tool in: they meet obstacles most often, and a colliding state ends at
     * its first contact (a free one tests every body either way). The cheap tests of every body
     * (bounds, tables, probes) come before any descent: three in four colliding cage states are
     * found by a probe, most of them after the descents of the bodies tested before. */
    Pending pending[PENDING];
    int n_pending = 0, descended = -1; /* the body whose obstacles `decided` holds */
    uint8_t decided[m->n_obstacles > 0 ? m->n_obstacles : 1];
    for (int b = m->n_bodies - 1; b >= 0; --b) {
        const double *t = f + 12 * m->body_joint[b];
        const uint8_t *check = m->check + (long)b * m->n_obstacles;
        double margin = g->body ? g->body[b] : 0.0;
        int root = m->body_root[b], own = !g->step || margin <= 0.0; /* own: the state's margin is in */
        double w[3];
        place(t, m->node_c + 3 * root, w);
        memset(touched, 0, sizeof touched);
        int group = groups ? m->body_group[b] : -1;
        for (int p = 0; p < m->n_parts; ++p) {
            int o = m->part_owner[p];
            if (!check[o] || touched[o])
                continue;
            double gap = -INFINITY;
            if (group >= 0) {
                double *cached = part_gap + group * m->n_parts + p;
                if (isnan(*cached))
                    *cached = group_part_gap(m, p, sphere + 4 * group, hull + 6 * group,
                                             m->group_capsule[7 * group + 6]);
                gap = *cached;
            }
            if (body_bounds_apart(m, b, p, w, capsule + 6 * b, gap, margin))
                continue;
            if (!own) { /* near something: the state's own margin, where smaller */
                own = 1;
                margin = state_margin(m, f, b, capsule + 6 * b, w, g->step, m->body_joint[b], -1, margin);
                if (body_bounds_apart(m, b, p, w, capsule + 6 * b, gap, margin))
                    continue;
            }
            int table = m->bo_table[(long)b * m->n_obstacles + o];
            double clear = -INFINITY;
            if (table >= 0) { /* a table is of the whole obstacle: it decides every part */
                int64_t witness[TABLE_LEVELS];
                clear = table_clearance(m, table, q, witness);
                if (clear > margin) {
                    touched[o] = 1;
                    continue;
                }
                if (clear <= 0.0 && some_witness_holds(m, t, IDENTITY, witness))
                    return -1;
            }
            if (n_pending == PENDING) { /* full: the descents so far now */
                if (descend(m, f, capsule, pending, n_pending, decided, &descended, &count, rows, near))
                    return -1;
                n_pending = 0;
            }
            Pending *e = pending + n_pending;
            if (primitive_part(m, p)) /* the body in the part's frame: once for the probes and both descents */
                relative(m->part_pose + 12 * p, t, e->local);
            if (m->part_kind[p] == MF_PART_BOX && probe_in_box(m, b, e->local, p))
                return -1;
            e->b = b, e->p = p, e->gap = gap, e->clear = clear, e->margin = margin;
            ++n_pending;
        }
    }
    if (descend(m, f, capsule, pending, n_pending, decided, &descended, &count, rows, near))
        return -1;
    for (int p = 0; p < m->n_pairs; ++p) {
        int a = m->pair_a[p], b = m->pair_b[p];
        const double *ta = f + 12 * m->body_joint[a];
        const double *tb = f + 12 * m->body_joint[b];
        double margin = g->pair ? g->pair[p] : 0.0;
        int group = groups ? m->body_group[b] : -1;
        double gap = -INFINITY;
        if (group >= 0 && group != m->body_group[a]) {
            double *cached = body_gap + group * m->n_bodies + a;
            if (isnan(*cached)) {
                const double *c = capsule + 6 * a;
                double r = m->body_capsule[7 * a + 6];
                *cached = sqrt(point_segment2(sphere + 4 * group, c, c + 3)) - sphere[4 * group + 3] - r;
                if (*cached <= 0.0 && m->group_capsule[7 * group + 6] >= 0.0) /* the group's capsule, if any */
                    *cached = max2(*cached, sqrt(segments2(hull + 6 * group, hull + 6 * group + 3, c, c + 3)) -
                                                m->group_capsule[7 * group + 6] - r);
            }
            gap = *cached;
        }
        if (pair_bounds_apart(m, a, b, capsule, gap, margin))
            continue;
        if (g->step && margin > 0.0) { /* near: the state's own margin, where smaller */
            margin = pair_state_margin(m, p, f, capsule, g->step, margin);
            if (pair_bounds_apart(m, a, b, capsule, gap, margin))
                continue;
        }
        double clear = -INFINITY;
        if (m->pair_table[p] >= 0) {
            int64_t witness[TABLE_LEVELS];
            clear = table_clearance(m, m->pair_table[p], q, witness);
            if (clear <= 0.0 && some_witness_holds(m, ta, tb, witness))
                return -1;
        }
        int hit = body_pair_touches(m, p, ta, tb, clear, margin);
        if (certified(hit, margin))
            continue;
        if (margin > 0.0)
            hit = pair_bounds_apart(m, a, b, capsule, gap, 0.0) ? 0 : body_pair_touches(m, p, ta, tb, clear, 0.0);
        if (hit == 2)
            return -1;
        *near = 1;
        if (hit == 0 || hit == 3)
            continue;
        int32_t *row = rows + 3 * count++;
        row[0] = a; row[1] = b; row[2] = 1;
    }
    return count;
}

/* states a batch or a round needs before threads are worth waking for it */
#define PARALLEL_FROM 16

/* Checks n states (n x dof), in parallel over states. Writes each state's joint frames
 * (n x dof x 12), its suspect rows at out + 3 * per_state * s, their number in counts[s]
 * (-1: in collision for certain, no rows) and whether it passed near something in near[s]. */
void mf_check(const Model *m, int n, const double *q, const Margins *g, double *frames, int32_t *out, int32_t *counts,
              uint8_t *near, int per_state)
{
    long dof = m->dof;
    if (n >= PARALLEL_FROM) {
#pragma omp parallel for schedule(dynamic, 4)
        for (int s = 0; s < n; ++s)
            counts[s] = check_state(m, q + dof * s, g, frames + dof * 12 * s, out + 3L * per_state * s, near + s);
    } else { /* not an `if` clause: libgomp enters even a region of one thread with a futex call */
        for (int s = 0; s < n; ++s)
            counts[s] = check_state(m, q + dof * s, g, frames + dof * 12 * s, out + 3L * per_state * s, near + s);
    }
}

/* The margins the edge check certifies state q's sample at, for the joint step `step` (dof,
 * signed): per body against obstacles (body, B) and per body pair (pair, n_pairs): how far half
 * of the step can move each (`state_margin`). For tests of that bound. */
void mf_state_margins(const Model *m, const double *q, const double *step, double *body, double *pair)
{
    double f[12 * 64], capsule[6 * (m->n_bodies > 0 ? m->n_bodies : 1)];
    if (m->dof > 64)
        return;
    forward(m, q, f);
    for (int b = 0; b < m->n_bodies; ++b) {
        const double *t = f + 12 * m->body_joint[b], *c = m->body_capsule + 7 * b;
        place(t, c, capsule + 6 * b);
        place(t, c + 3, capsule + 6 * b + 3);
    }
    for (int b = 0; b < m->n_bodies; ++b) {
        double w[3], global = stretched_margin(m->body_levers + (long)b * m->dof, step, m->dof);
        place(f + 12 * m->body_joint[b], m->node_c + 3 * m->body_root[b], w);
        body[b] = global > 0.0 ? state_margin(m, f, b, capsule + 6 * b, w, step, m->body_joint[b], -1, global) : 0.0;
    }
    for (int p = 0; p < m->n_pairs; ++p) {
        double global = stretched_margin(m->pair_levers + (long)p * m->dof, step, m->dof);
        pair[p] = global > 0.0 ? pair_state_margin(m, p, f, capsule, step, global) : 0.0;
    }
}

/* A contact witness of the pair (body a, body or obstacle `other`) at configuration q: two
 * intersecting triangles (global a << 32 | b), or -1 when the trees' triangles do not meet. */
int64_t mf_witness(const Model *m, const double *q, int a, int other, int other_is_body)
{
    double f[12 * 64];
    if (m->dof > 64)
        return -1;
    forward(m, q, f);
    const double *ta = f + 12 * m->body_joint[a];
    int64_t w = -1;
    if (other_is_body) {
        int hit = trees_touch(m, ta, m->body_root[a], f + 12 * m->body_joint[other], m->body_root[other], 0.0,
                              1 << 30, &w);
        return hit == 2 ? w : -1;
    }
    for (int p = 0; p < m->n_parts; ++p)
        if (m->part_owner[p] == other && m->part_kind[p] == MF_PART_TREE &&
            trees_touch(m, ta, m->body_root[a], IDENTITY, m->part_root[p], 0.0, 1 << 30, &w) == 2)
            return w;
    return -1;
}

static int compare_doubles(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

/* The state at t of the edge a -> b, as `check_state` (its count into *count); skipped (no rows, not
 * near) once *blocked is set, which a certain contact or a raised `stop` sets. */
static inline void check_edge_sample(const Model *m, const double *a, const double *b, double t, const Margins *g,
                                     double *frames, int32_t *rows, int32_t *count, uint8_t *near, int *blocked,
                                     const int32_t *stop)
{
    if (stop && __atomic_load_n(stop, __ATOMIC_RELAXED))
        __atomic_store_n(blocked, 1, __ATOMIC_RELAXED); /* the race is over: the edge is given up */
    if (__atomic_load_n(blocked, __ATOMIC_RELAXED)) {
        *count = 0, *near = 0;
        return;
    }
    double q[64];
    for (int k = 0; k < m->dof; ++k)
        q[k] = a[k] + t * (b[k] - a[k]);
    *count = check_state(m, q, g, frames, rows, near);
    if (*count < 0)
        __atomic_store_n(blocked, 1, __ATOMIC_RELAXED);
}

/* Checks the states at t[from .. to) of the edge a -> b, in parallel when `parallel` is set and
 * they are many; sets *blocked when one of them is in collision for certain (the states not yet
 * started then are skipped: no rows, not near). */
static void check_edge_range(const Model *m, const double *a, const double *b, const double *t, int from, int to,
                             const Margins *g, double *frames, int32_t *out, int32_t *counts, uint8_t *near,
                             int per_state, int parallel, int *blocked, const int32_t *stop)
{
    if (parallel && to - from >= PARALLEL_FROM) {
#pragma omp parallel for schedule(dynamic, 4)
        for (int i = from; i < to; ++i)
            check_edge_sample(m, a, b, t[i], g, frames + (long)i * m->dof * 12, out + 3L * per_state * i, counts + i,
                              near + i, blocked, stop);
    } else { /* not an `if` clause: libgomp enters even a region of one thread with a futex call */
        for (int i = from; i < to; ++i)
            check_edge_sample(m, a, b, t[i], g, frames + (long)i * m->dof * 12, out + 3L * per_state * i, counts + i,
                              near + i, blocked, stop);
    }
}

/* states of a round checked one by one before the rest go to several threads: a blocked edge
 * mostly fails at its first samples (the middle, the quarters), and threads started for it would
 * each check a chunk first (a refused shortcut: 40 us median on two threads, 9 us on one) */
#define SERIAL_HEAD 4

/* Checks the states at t[first .. first + count) of the edge a -> b (after SERIAL_HEAD of them,
 * in parallel when `parallel` is set); 1 when one of them is in collision for certain. */
static int check_edge_states(const Model *m, const double *a, const double *b, const double *t, int first, int count,
                             const Margins *g, double *frames, int32_t *out, int32_t *counts, uint8_t *near,
                             int per_state, int parallel, const int32_t *stop)
{
    int blocked = 0, head = parallel && count > SERIAL_HEAD ? SERIAL_HEAD : count;
    check_edge_range(m, a, b, t, first, first + head, g, frames, out, counts, near, per_state, 0, &blocked, stop);
    check_edge_range(m, a, b, t, first + head, first + count, g, frames, out, counts, near, per_state,
                     parallel && !blocked, &blocked, stop); /* blocked: no threads woken to skip the rest */
    return blocked;
}

/* Writes the samples t = (steps - stride * k) / steps, k in [0, count), from t[laid] on, coarse to
 * fine: the odd multiples of P/2 (the middle), of P/4 (the quarters), then k = 0 (the edge's end),
 * then the odd multiples of P/8, ..., 1 (P the least power of two >= count), so that a round
 * stopped at its first colliding state meets an obstacle after a few states wherever on the edge
 * it lies. The end comes after the quarters: on a planner's blocked edges the obstacle lies
 * mid-edge far more often than at the end (cage: 84 % of them have a free end). `skip` > 0 leaves
 * out k = 0 and the multiples of `skip` (an earlier round's). Returns the index after the last
 * sample written. */
static int lay_out(double *t, int laid, int steps, int count, int stride, int skip)
{
    int top = 1, level = 0;
    while (top < count)
        top <<= 1;
    for (int s = top >> 1; s >= 1; s >>= 1, ++level) {
        if (level == 2 && !skip)
            t[laid++] = 1.0;
        for (int k = s; k < count; k += 2 * s)
            if (!skip || k % skip)
                t[laid++] = (double)(steps - stride * k) / steps;
    }
    if (level <= 2 && !skip) /* a round of fewer than three levels: the end last */
        t[laid++] = 1.0;
    return laid;
}

/* The certified edge check: samples at t = i / steps (the end and every eighth first when split,
 * then the rest; each round coarse to fine, `lay_out`), each certified when every pair is farther
 * apart than half of what the move to a neighbour can close (the lever arms: then no point between
 * them comes closer, since a distance changes at most as fast as the motion). A sample not
 * certified is replaced by two probes at +-1/4 of its spacing, certified at half its margin, and so
 * on for `refine` rounds; a sample not certified in the last round fails the edge. It pauses after
 * a round whose states have suspect rows, so that FCL can decide them before more states are
 * checked; `resume` (4 ints: round, states so far, first state of the round, 0) carries the
 * position between calls and starts zeroed. Returns -1 when a state is in collision for certain,
 * -3 when a state of the last round is not certified, -2 when `capacity` states are not enough,
 * else the number of states checked so far; resume[3] is 1 when it paused and 0 when the edge is
 * done. t[], frames, suspect rows and counts are kept per state, as mf_check writes them. A
 * round's states are checked by several threads when `parallel` is set. `coarse` stops after the
 * first round of a split edge (the end and every eighth), certifying nothing: a lazy planner's
 * screen, whose edges on a path get the whole check later. */
static int mf_edge(const Model *m, const double *a, const double *b, int steps, int split, int refine, int coarse,
                   double *t, double *frames, int32_t *out, int32_t *counts, uint8_t *near, int per_state,
                   int capacity, int32_t *resume, int parallel, const int32_t *stop)
{
    if (m->dof > 64 || steps + 1 > capacity)
        return -2;
    int round = resume[0], n = resume[1], first = resume[2];
    int nb = m->n_bodies, np_ = m->n_pairs, rounds_main = split ? 2 : 1;
    /* the samples' margins: half of what the step to the next sample can move a body or a pair */
    double step[64], margin[nb + np_ > 0 ? nb + np_ : 1];
    for (int k = 0; k < m->dof; ++k)
        step[k] = fabs(b[k] - a[k]) / steps;
    for (int i = 0; i < nb + np_; ++i) {
        const double *lever = i < nb ? m->body_levers + (long)i * m->dof : m->pair_levers + (long)(i - nb) * m->dof;
        margin[i] = stretched_margin(lever, step, m->dof);
    }
    resume[3] = 0;
    if (round == 0) { /* lay out the main samples: the end and every eighth from it, then the rest */
        int stride = split ? 8 : 1;
        int laid = lay_out(t, 0, steps, steps / stride + 1, stride, 0);
        if (split)
            lay_out(t, laid, steps, steps + 1, 1, 8);
        n = first = 0;
    }
    double scaled[nb + np_ > 0 ? nb + np_ : 1], scaled_step[64];
    Margins g = {nb ? scaled : NULL, np_ ? scaled + nb : NULL, scaled_step};
    /* a screen certifies nothing: its samples at zero margin decide the same contacts (margins only
     * decide which free states are near), with tighter bounds and shallower descents */
    static const Margins none = {NULL, NULL, NULL};
    const Margins *use = coarse == 1 && split ? &none : &g;
    int last = coarse && split ? 1 : rounds_main + refine;
    for (; round < last; ++round) {
        int level = round - rounds_main + 1; /* refinement level, < 1 for the main rounds */
        double factor = level > 0 ? 1.0 / (double)(1 << level) : 1.0;
        for (int k = 0; k < nb + np_; ++k)
            scaled[k] = margin[k] * factor;
        for (int k = 0; k < m->dof; ++k)
            scaled_step[k] = (b[k] - a[k]) / steps * factor; /* signed: the joints' motions add as vectors */
        int begin = n, end;
        if (level <= 0) {
            end = split && round == 0 ? steps / 8 + 1 : steps + 1; /* the first round holds every eighth */
        } else {
            /* probes around the states of the previous round (or of both main rounds) not certified */
            int from = level == 1 ? 0 : first;
            double half = 1.0 / ((double)steps * (double)(2 << level));
            end = n;
            for (int i = from; i < n; ++i) {
                if (!near[i])
                    continue;
                for (int side = -1; side <= 1; side += 2) {
                    double p = t[i] + side * half;
                    if (p <= 0.0 || p >= 1.0)
                        continue;
                    if (end >= capacity)
                        return -2;
                    t[end++] = p;
                }
            }
            if (end == n)
                break; /* every state certified: no more rounds */
            qsort(t + n, end - n, sizeof(double), compare_doubles);
            int unique = n;
            for (int i = n; i < end; ++i)
                if (unique == n || t[i] != t[unique - 1])
                    t[unique++] = t[i];
            end = unique;
        }
        if (check_edge_states(m, a, b, t, begin, end - begin, use, frames, out, counts, near, per_state, parallel, stop))
            return -1;
        n = end;
        first = begin;
        int suspects = 0;
        for (int i = begin; i < end && !suspects; ++i)
            suspects = counts[i] > 0;
        if (suspects && round + 1 < last) {
            resume[0] = round + 1, resume[1] = n, resume[2] = first, resume[3] = 1;
            return n;
        }
    }
    resume[0] = last, resume[1] = n, resume[2] = first;
    if (last < rounds_main + refine)
        return n; /* coarse: no certificate asked */
    for (int i = refine ? first : 0; i < n; ++i)
        if (near[i])
            return -3; /* not certified at the last round's margins */
    return n;
}

/* ---- whole edge checks for compiled planners ------------------------------------------------ */

/* Decides suspect rows (state, body, other, is_body) of the states whose joint frames are given
 * (n_states x dof x 12): 1 when one of them is a contact, 0 when none is, < 0 on an error. */
typedef int (*ContactFn)(const double *frames, int n_states, const int32_t *rows, int n_rows);

/* Everything one planner thread needs to check edges as motion_valid does (sampled, refined
 * near contact), with buffers that grow as edges need them. */
typedef struct {
    const Model *m;
    double resolution;
    int refine, split_from, parallel, per_state, capacity, row_capacity;
    ContactFn contact;
    double *t, *frames;
    int32_t *out, *counts, *rows;
    uint8_t *near;
    int64_t edges, states, contact_calls, uncertified; /* what it did, for the caller's statistics */
    const int32_t *stop; /* NULL, or a race's flag: once it is up, an edge in progress is given up (0) */
} EdgeCheck;

static int edge_check_grow(EdgeCheck *c, int capacity)
{
    const Model *m = c->m;
    double *t = realloc(c->t, sizeof(double) * capacity);
    if (t)
        c->t = t;
    double *frames = realloc(c->frames, sizeof(double) * 12L * m->dof * capacity);
    if (frames)
        c->frames = frames;
    int32_t *out = realloc(c->out, sizeof(int32_t) * 3L * c->per_state * capacity);
    if (out)
        c->out = out;
    int32_t *counts = realloc(c->counts, sizeof(int32_t) * capacity);
    if (counts)
        c->counts = counts;
    uint8_t *near = realloc(c->near, capacity);
    if (near)
        c->near = near;
    if (!t || !frames || !out || !counts || !near)
        return -1;
    c->capacity = capacity;
    return 0;
}

/* Makes the check give up an edge in progress (answering 0) once *stop is set (NULL: never): a
 * racing search that lost ends within a state, not after its edge. */
void mf_edge_check_stop(EdgeCheck *c, const int32_t *stop) { c->stop = stop; }

void mf_edge_check_free(EdgeCheck *c)
{
    if (!c)
        return;
    free(c->t), free(c->frames), free(c->out), free(c->counts), free(c->near), free(c->rows);
    free(c);
}

EdgeCheck *mf_edge_check_new(const Model *m, double resolution, int refine, int split_from, ContactFn contact,
                             int parallel)
{
    EdgeCheck *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    c->m = m, c->resolution = resolution, c->refine = refine, c->split_from = split_from;
    c->contact = contact, c->parallel = parallel;
    c->per_state = m->n_bodies * m->n_obstacles + m->n_pairs;
    if (c->per_state < 1)
        c->per_state = 1;
    if (edge_check_grow(c, 1024)) {
        mf_edge_check_free(c);
        return NULL;
    }
    return c;
}

/* The suspect rows of states [from, to) as (state, body, other, is_body), into c->rows. */
static int edge_check_rows(EdgeCheck *c, int from, int to)
{
    int n = 0;
    for (int s = from; s < to; ++s)
        n += c->counts[s] > 0 ? c->counts[s] : 0;
    if (n > c->row_capacity) {
        int32_t *rows = realloc(c->rows, sizeof(int32_t) * 4L * n);
        if (!rows)
            return -1;
        c->rows = rows, c->row_capacity = n;
    }
    int k = 0;
    for (int s = from; s < to; ++s)
        for (int r = 0; r < c->counts[s]; ++r, ++k) {
            const int32_t *row = c->out + 3L * c->per_state * s + 3L * r;
            c->rows[4 * k] = s, c->rows[4 * k + 1] = row[0], c->rows[4 * k + 2] = row[1], c->rows[4 * k + 3] = row[2];
        }
    return n;
}

/* The edge a -> b through mf_edge, its suspects decided by c->contact: 1 free (certified, or with
 * `coarse` free at its first round's samples), 2 free and certified with `coarse` (an edge too
 * short to split gets the whole check; with `coarse` 2, the triage, so does an edge a sample of
 * whose first round is near contact), 0 not, -1 on an error (no memory, or the contact callback
 * failed). */
static int motion_check(EdgeCheck *c, const double *a, const double *b, int coarse)
{
    const Model *m = c->m;
    double longest = 0.0;
    for (int k = 0; k < m->dof; ++k)
        longest = max2(longest, fabs(b[k] - a[k]));
    int steps = (int)ceil(longest / c->resolution);
    if (steps < 1)
        steps = 1;
    int split = steps >= c->split_from;
    c->edges++;
    int need = 2 * (steps + 1) + 256;
    for (;;) {
        if (need > c->capacity && edge_check_grow(c, need))
            return -1;
        int32_t resume[4] = {0, 0, 0, 0};
        int decided = 0, n, screening = coarse;
        for (;;) {
            n = mf_edge(m, a, b, steps, split, c->refine, screening, c->t, c->frames, c->out, c->counts, c->near,
                        c->per_state, c->capacity, resume, c->parallel, c->stop);
            if (n < 0)
                break;
            int rows = edge_check_rows(c, decided, n);
            if (rows < 0)
                return -1;
            if (rows > 0) {
                c->contact_calls++;
                int hit = c->contact(c->frames, n, c->rows, rows);
                if (hit)
                    return hit > 0 ? 0 : -1;
            }
            decided = n;
            if (!resume[3] && screening == 2 && split) { /* triage: a screen near contact goes on whole */
                int near = 0;
                for (int i = 0; i < n && !near; ++i)
                    near = c->near[i];
                if (near) {
                    screening = 0;
                    continue;
                }
            }
            if (!resume[3])
                break;
        }
        if (n == -2) { /* the refinement probes need more room: the edge again, with more */
            if (need > (1 << 22))
                return -1;
            need *= 4;
            continue;
        }
        c->states += n > 0 ? n : 0;
        c->uncertified += n == -3;
        return n < 0 ? 0 : !coarse ? 1 : !split || !screening ? 2 : 1;
    }
}

/* Is the straight joint-space edge a -> b certified free (mf_edge)? 1 free, 0 not (a contact, or
 * not certified), -1 on an error (no memory, or the contact callback failed). */
int mf_motion_free(void *context, const double *a, const double *b)
{
    return motion_check(context, a, b, 0);
}

/* A lazy planner's screen of the edge a -> b: 0 blocked at its first round's samples, 1 free there
 * (the whole check, mf_motion_free, is still to come), 2 certified free (an edge too short to
 * split: its whole check ran), -1 on an error. */
int mf_motion_screen(void *context, const double *a, const double *b)
{
    return motion_check(context, a, b, 1);
}

/* The screen, and the whole check at once when a screened sample is near contact (not certified
 * at its margin): 0 blocked, 1 free at the screen's samples, none near, 2 certified free. */
int mf_motion_triage(void *context, const double *a, const double *b)
{
    return motion_check(context, a, b, 2);
}

/* Are the n - 1 straight edges between consecutive states (n x dof) all certified free
 * (mf_motion_free, in order, stopping at the first that is not)? 1 free, 0 not, -1 on an error. */
int mf_path_free(void *context, const double *states, int n)
{
    int dof = ((EdgeCheck *)context)->m->dof;
    for (int i = 0; i + 1 < n; ++i) {
        int free = mf_motion_free(context, states + (long)i * dof, states + (long)(i + 1) * dof);
        if (free != 1)
            return free;
    }
    return 1;
}

/* the sizes of the structs the bindings mirror, in the order of STRUCTS in sphere_kernel.py: writes
 * at most n, returns how many there are */
int mf_struct_sizes(int64_t *out, int n)
{
    const int64_t sizes[] = {(int64_t)sizeof(Model), (int64_t)sizeof(Margins)};
    const int count = (int)(sizeof sizes / sizeof sizes[0]);
    for (int i = 0; i < n && i < count; ++i)
        out[i] = sizes[i];
    return count;
}
