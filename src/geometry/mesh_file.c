/* mesh_file.c - reading a mesh file and checking it before assimp parses it
 * (mesh_file.h).
 *
 * PLY: the header is parsed line by line (magic "ply", "format ascii|binary_little_endian|
 * binary_big_endian 1.0", comments, "element NAME COUNT", "property TYPE NAME",
 * "property list COUNT_TYPE ITEM_TYPE NAME", "end_header"); then the data is walked
 * entry by entry, so a count that the file cannot hold, data cut short, a list count past
 * the end, a non-finite x, y or z or a face index outside [0, vertex count) is found
 * before assimp sees the file (blank lines are refused: assimp takes a "\r\n" line for an
 * entry). Counts are first checked against the bytes left (each
 * entry takes at least its scalars' and list counts' bytes, in ASCII two characters a
 * value). Every element has at least one property, so each entry
 * takes at least one byte and the walk is linear in the file size. ASCII entries are one
 * line each with exactly their values (a stricter reading than assimp's: whatever passes
 * here means the same to assimp).
 *
 * OBJ: line by line; "v", "vt", "vn" are counted (the first three numbers of "v" must be
 * finite) and every index of "f", "l", "p" must name an element defined before it (1 ..
 * n, or -n .. -1 counting back). "mtllib" lines become comments so that assimp opens no
 * other file; a backslash line continuation (assimp joins such lines) is refused.
 *
 * Sizes are checked for overflow (core/checked.h). */
#include "geometry/mesh_file.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/checked.h"
#include "core/status.h"

#define MAX_ELEMENTS 16
#define MAX_PROPS 32
#define MAX_TOKENS 8
#define TOKEN_CHARS 32

/* a * b and a + b without wrapping; 0 when the result does not fit. */

/* ---------------------------------------------------------------------------------- */
/* Reading */

static ptpb_status read_fd(int fd, const char *path, struct mesh_file *m)
{
    struct stat st;
    if (fstat(fd, &st) != 0)
        return error_set(PTPB_ERR_IO, "%s: cannot read mesh: %s", path, strerror(errno));
    if (!S_ISREG(st.st_mode))
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: not a regular file", path);
    if ((uint64_t)st.st_size > MESH_FILE_MAX_BYTES)
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: %lld bytes, more than the limit of %zu", path,
                         (long long)st.st_size, MESH_FILE_MAX_BYTES);
    if (st.st_size == 0)
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: an empty file", path);
    size_t size = (size_t)st.st_size, n = 0;
    m->data = malloc(size + 1);
    if (!m->data)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory reading the mesh (%zu bytes)", path, size);
    while (n < size) {
        ssize_t r = read(fd, m->data + n, size - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0) /* the file shrank or failed while being read */
            return error_set(PTPB_ERR_IO, "%s: cannot read mesh: %s", path, r < 0 ? strerror(errno) : "file shrank");
        n += (size_t)r;
    }
    m->data[size] = 0;
    m->size = size;
    return PTPB_OK;
}

static int has_extension(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && strcasecmp(path + n - e, ext) == 0;
}

ptpb_status mesh_file_read(const char *path, struct mesh_file *m)
{
    memset(m, 0, sizeof *m);
    int fd = open(path, O_RDONLY | O_CLOEXEC | O_NONBLOCK); /* O_NONBLOCK: a FIFO does not block */
    if (fd < 0)
        return error_set(PTPB_ERR_IO, "%s: cannot read mesh: %s", path, strerror(errno));
    ptpb_status st = read_fd(fd, path, m);
    close(fd);
    if (st == PTPB_OK) {
        if (m->size >= 4 && (memcmp(m->data, "ply\n", 4) == 0 || memcmp(m->data, "ply\r", 4) == 0))
            m->format = MESH_PLY;
        else if (has_extension(path, ".obj"))
            m->format = MESH_OBJ;
        else
            st = error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: not a PLY file (no \"ply\" magic) and not named "
                                           "*.obj (ptpb reads OBJ and PLY meshes)", path);
    }
    if (st == PTPB_OK)
        st = mesh_file_check(m, path);
    if (st != PTPB_OK)
        mesh_file_fini(m);
    return st;
}

void mesh_file_fini(struct mesh_file *m)
{
    free(m->data);
    m->data = NULL;
    m->size = 0;
}

/* ---------------------------------------------------------------------------------- */
/* Lines and tokens */

struct cursor {
    const char *data;
    size_t size, pos;
    int line; /* 1-based number of the line last read */
};

/* The next line [*start, *start + *len) without its "\n" or "\r\n"; 0 at the end of
 * the data (a last line without "\n" is returned when allow_last). */
static int next_line(struct cursor *c, const char **start, size_t *len, int allow_last)
{
    if (c->pos >= c->size)
        return 0;
    const char *p = c->data + c->pos;
    const char *nl = memchr(p, '\n', c->size - c->pos);
    if (!nl && !allow_last)
        return 0;
    size_t n = nl ? (size_t)(nl - p) : c->size - c->pos;
    c->pos += n + (nl != NULL);
    if (n > 0 && p[n - 1] == '\r')
        n--;
    *start = p;
    *len = n;
    c->line++;
    return 1;
}

struct tokens {
    int n;
    char t[MAX_TOKENS][TOKEN_CHARS];
    int too_long; /* a token did not fit, or there were more than MAX_TOKENS */
};

static void tokenize(const char *s, size_t len, struct tokens *tk)
{
    size_t i = 0;
    tk->n = 0;
    tk->too_long = 0;
    while (i < len) {
        while (i < len && (s[i] == ' ' || s[i] == '\t'))
            i++;
        size_t b = i;
        while (i < len && s[i] != ' ' && s[i] != '\t')
            i++;
        if (i == b)
            break;
        if (tk->n == MAX_TOKENS || i - b >= TOKEN_CHARS) {
            tk->too_long = 1;
            return;
        }
        memcpy(tk->t[tk->n], s + b, i - b);
        tk->t[tk->n++][i - b] = 0;
    }
}

/* Decimal digits only (no sign, no spaces), at most UINT64_MAX. */
static int parse_u64(const char *s, uint64_t *out)
{
    uint64_t v = 0;
    if (!*s)
        return 0;
    for (; *s; s++)
        if (*s < '0' || *s > '9' || !size_mul_ok(v, 10, &v) || !size_add_ok(v, (uint64_t)(*s - '0'), &v))
            return 0;
    *out = v;
    return 1;
}

/* ---------------------------------------------------------------------------------- */
/* PLY header */

enum ply_type { T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 };
enum ply_role { ROLE_NONE, ROLE_COORD, ROLE_INDEX };
enum ply_format { PLY_ASCII, PLY_LE, PLY_BE };

struct ply_prop {
    int is_list;
    enum ply_type type, count_type; /* count_type: lists only */
    enum ply_role role;
};

struct ply_element {
    char name[TOKEN_CHARS];
    uint64_t count;
    int n_props;
    struct ply_prop props[MAX_PROPS];
};

struct ply_header {
    enum ply_format format;
    int n_elements;
    struct ply_element el[MAX_ELEMENTS];
    uint64_t n_vertices;
};

static int ply_type_of(const char *s, enum ply_type *t)
{
    static const char *const names[][2] = {{"char", "int8"},   {"uchar", "uint8"},   {"short", "int16"},
                                           {"ushort", "uint16"}, {"int", "int32"},     {"uint", "uint32"},
                                           {"float", "float32"}, {"double", "float64"}};
    for (int i = 0; i < 8; i++)
        if (strcmp(s, names[i][0]) == 0 || strcmp(s, names[i][1]) == 0) {
            *t = (enum ply_type)i;
            return 1;
        }
    return 0;
}

static size_t ply_type_size(enum ply_type t)
{
    switch (t) {
    case T_I8:
    case T_U8: return 1;
    case T_I16:
    case T_U16: return 2;
    case T_I32:
    case T_U32:
    case T_F32: return 4;
    case T_F64: return 8;
    }
    return 8;
}

static int ply_type_is_int(enum ply_type t) { return t != T_F32 && t != T_F64; }

static ptpb_status ply_bad(const char *what, const struct cursor *c, const char *why)
{
    return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: PLY header line %d: %s", what, c->line, why);
}

static ptpb_status ply_property(struct ply_header *h, const struct tokens *tk, const struct cursor *c,
                                const char *what)
{
    if (h->n_elements == 0)
        return ply_bad(what, c, "a property before any element");
    struct ply_element *e = &h->el[h->n_elements - 1];
    if (e->n_props == MAX_PROPS)
        return ply_bad(what, c, "more than 32 properties in one element");
    struct ply_prop *p = &e->props[e->n_props];
    memset(p, 0, sizeof *p);
    const char *name;
    if (tk->n == 5 && strcmp(tk->t[1], "list") == 0) {
        p->is_list = 1;
        if (!ply_type_of(tk->t[2], &p->count_type) || !ply_type_of(tk->t[3], &p->type))
            return ply_bad(what, c, "unknown type in a list property");
        if (!ply_type_is_int(p->count_type))
            return ply_bad(what, c, "the count of a list property must be of an integer type");
        name = tk->t[4];
    } else if (tk->n == 3) {
        if (!ply_type_of(tk->t[1], &p->type))
            return ply_bad(what, c, "unknown property type (char, uchar, short, ushort, int, uint, float, double)");
        name = tk->t[2];
    } else {
        return ply_bad(what, c, "expected \"property TYPE NAME\" or \"property list TYPE TYPE NAME\"");
    }
    int is_index = strcmp(name, "vertex_indices") == 0 || strcmp(name, "vertex_index") == 0;
    int is_coord = strcmp(e->name, "vertex") == 0 && (!strcmp(name, "x") || !strcmp(name, "y") || !strcmp(name, "z"));
    if (is_index && (!p->is_list || !ply_type_is_int(p->type)))
        return ply_bad(what, c, "vertex indices must be a list of an integer type");
    if (is_coord && p->is_list)
        return ply_bad(what, c, "a vertex coordinate must not be a list");
    p->role = is_index ? ROLE_INDEX : is_coord ? ROLE_COORD : ROLE_NONE;
    e->n_props++;
    return PTPB_OK;
}

static ptpb_status ply_element(struct ply_header *h, const struct tokens *tk, const struct cursor *c,
                               const char *what)
{
    if (h->n_elements > 0 && h->el[h->n_elements - 1].n_props == 0)
        return ply_bad(what, c, "the element before has no property");
    if (h->n_elements == MAX_ELEMENTS)
        return ply_bad(what, c, "more than 16 elements");
    if (tk->n != 3)
        return ply_bad(what, c, "expected \"element NAME COUNT\"");
    struct ply_element *e = &h->el[h->n_elements];
    memset(e, 0, sizeof *e);
    snprintf(e->name, sizeof e->name, "%s", tk->t[1]);
    if (!parse_u64(tk->t[2], &e->count))
        return ply_bad(what, c, "the element count is not a non-negative integer");
    if (strcmp(e->name, "tristrips") == 0)
        return ply_bad(what, c, "triangle strips (element tristrips) are not supported");
    for (int i = 0; i < h->n_elements; i++)
        if (strcmp(h->el[i].name, e->name) == 0 && (!strcmp(e->name, "vertex") || !strcmp(e->name, "face")))
            return ply_bad(what, c, "a second vertex or face element");
    if (strcmp(e->name, "vertex") == 0)
        h->n_vertices = e->count;
    h->n_elements++;
    return PTPB_OK;
}

/* One header line after the magic; *done at end_header. */
static ptpb_status ply_header_line(struct ply_header *h, const char *s, size_t len, const struct cursor *c,
                                   int *done, int *have_format, const char *what)
{
    struct tokens tk;
    if (memchr(s, 0, len))
        return ply_bad(what, c, "a NUL byte in the header");
    tokenize(s, len, &tk);
    if (tk.n > 0 && (strcmp(tk.t[0], "comment") == 0 || strcmp(tk.t[0], "obj_info") == 0))
        return PTPB_OK;
    if (tk.too_long)
        return ply_bad(what, c, "a line with too many or too long words");
    if (tk.n == 0)
        return ply_bad(what, c, "an empty line");
    if (strcmp(tk.t[0], "format") == 0) {
        static const char *const formats[] = {"ascii", "binary_little_endian", "binary_big_endian"};
        int k = -1;
        for (int i = 0; i < 3 && tk.n == 3; i++)
            if (strcmp(tk.t[1], formats[i]) == 0)
                k = i;
        if (k < 0 || strcmp(tk.t[2], "1.0") != 0 || *have_format)
            return ply_bad(what, c, "expected one \"format ascii|binary_little_endian|binary_big_endian 1.0\"");
        h->format = (enum ply_format)k;
        *have_format = 1;
        return PTPB_OK;
    }
    if (!*have_format)
        return ply_bad(what, c, "expected the format line");
    if (strcmp(tk.t[0], "element") == 0)
        return ply_element(h, &tk, c, what);
    if (strcmp(tk.t[0], "property") == 0)
        return ply_property(h, &tk, c, what);
    if (strcmp(tk.t[0], "end_header") == 0 && tk.n == 1) {
        if (h->n_elements > 0 && h->el[h->n_elements - 1].n_props == 0)
            return ply_bad(what, c, "the last element has no property");
        *done = 1;
        return PTPB_OK;
    }
    return ply_bad(what, c, "not a PLY header line (format, comment, element, property or end_header)");
}

static ptpb_status ply_read_header(struct cursor *c, struct ply_header *h, const char *what)
{
    const char *s;
    size_t len;
    int done = 0, have_format = 0;
    next_line(c, &s, &len, 0); /* the magic, checked by the caller */
    while (!done) {
        if (!next_line(c, &s, &len, 0))
            return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: the PLY header is not complete (no end_header "
                                             "line)", what);
        ptpb_status st = ply_header_line(h, s, len, c, &done, &have_format, what);
        if (st)
            return st;
    }
    if (h->n_vertices > INT32_MAX / 3)
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: %llu vertices, more than ptpb can hold", what,
                         (unsigned long long)h->n_vertices);
    return PTPB_OK;
}

/* ---------------------------------------------------------------------------------- */
/* PLY data */

struct ply_walk {
    struct cursor c;
    const struct ply_header *h;
    const char *what;
    int element;    /* index of the element being walked */
    uint64_t entry; /* index of its entry */
};

static ptpb_status walk_error(const struct ply_walk *w, const char *why)
{
    const struct ply_element *e = &w->h->el[w->element];
    int known = !strcmp(e->name, "vertex") || !strcmp(e->name, "face");
    char name[48]; /* no name from the file but vertex and face */
    if (known)
        snprintf(name, sizeof name, "%s", e->name);
    else
        snprintf(name, sizeof name, "element %d", w->element + 1);
    return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: PLY %s %llu (from 0, of %llu): %s", w->what, name,
                     (unsigned long long)w->entry, (unsigned long long)e->count, why);
}

/* The value role asks for: a coordinate must be finite, an index in [0, n_vertices). */
static ptpb_status check_value(const struct ply_walk *w, enum ply_role role, double v)
{
    if (role == ROLE_COORD && !isfinite(v))
        return walk_error(w, "a vertex coordinate is not finite");
    if (role == ROLE_INDEX && !(v >= 0 && v < (double)w->h->n_vertices))
        return walk_error(w, "a vertex index is outside [0, vertex count)");
    return PTPB_OK;
}

static double binary_value(const unsigned char *p, enum ply_type t, int big)
{
    unsigned char b[8];
    size_t n = ply_type_size(t);
    for (size_t i = 0; i < n; i++)
        b[i] = big ? p[n - 1 - i] : p[i];
    int8_t i8;
    int16_t i16;
    int32_t i32;
    uint16_t u16;
    uint32_t u32;
    float f;
    double d;
    switch (t) {
    case T_I8: memcpy(&i8, b, 1); return i8;
    case T_U8: return b[0];
    case T_I16: memcpy(&i16, b, 2); return i16;
    case T_U16: memcpy(&u16, b, 2); return u16;
    case T_I32: memcpy(&i32, b, 4); return i32;
    case T_U32: memcpy(&u32, b, 4); return u32;
    case T_F32: memcpy(&f, b, 4); return f;
    case T_F64: memcpy(&d, b, 8); return d;
    }
    return 0;
}

/* The next value of type t, or 0 when the data ends first. */
static int binary_take(struct ply_walk *w, enum ply_type t, double *v)
{
    size_t n = ply_type_size(t);
    if (w->c.size - w->c.pos < n)
        return 0;
    *v = binary_value((const unsigned char *)w->c.data + w->c.pos, t, w->h->format == PLY_BE);
    w->c.pos += n;
    return 1;
}

static ptpb_status binary_prop(struct ply_walk *w, const struct ply_prop *p)
{
    double v;
    if (!binary_take(w, p->is_list ? p->count_type : p->type, &v))
        return walk_error(w, "the data ends inside this entry (file cut short?)");
    if (!p->is_list)
        return check_value(w, p->role, v);
    if (v < 0)
        return walk_error(w, "a negative list count");
    uint64_t bytes;
    if (!size_mul_ok((uint64_t)v, ply_type_size(p->type), &bytes) || bytes > w->c.size - w->c.pos)
        return walk_error(w, "a list runs past the end of the data (file cut short?)");
    if (p->role == ROLE_INDEX && v < 3)
        return walk_error(w, "a face with fewer than 3 vertices");
    if (p->role == ROLE_NONE) {
        w->c.pos += (size_t)bytes;
        return PTPB_OK;
    }
    for (uint64_t k = (uint64_t)v; k > 0; k--) {
        binary_take(w, p->type, &v);
        ptpb_status st = check_value(w, p->role, v);
        if (st)
            return st;
    }
    return PTPB_OK;
}

/* ASCII: a number token of the given type (integers: optional '-', digits; reals:
 * digits, sign, '.', 'e'; no "nan", "inf" or hex). */
static int ascii_number(const char *s, size_t len, enum ply_type t, double *v)
{
    char buf[TOKEN_CHARS];
    if (len == 0 || len >= sizeof buf)
        return 0;
    memcpy(buf, s, len);
    buf[len] = 0;
    const char *allowed = ply_type_is_int(t) ? "-0123456789" : "+-.0123456789eE";
    if (strspn(buf, allowed) != len || (ply_type_is_int(t) && strchr(buf + 1, '-')))
        return 0;
    char *end;
    errno = 0;
    *v = strtod(buf, &end);
    return *end == 0 && errno == 0 && !(ply_type_is_int(t) && (*v < -2147483648.0 || *v > 4294967295.0));
}

/* The next whitespace-separated token of the line [s, s + len) from *i. */
static int ascii_take(const char *s, size_t len, size_t *i, enum ply_type t, double *v)
{
    while (*i < len && (s[*i] == ' ' || s[*i] == '\t'))
        (*i)++;
    size_t b = *i;
    while (*i < len && s[*i] != ' ' && s[*i] != '\t')
        (*i)++;
    return *i > b && ascii_number(s + b, *i - b, t, v);
}

static ptpb_status ascii_prop(struct ply_walk *w, const struct ply_prop *p, const char *s, size_t len, size_t *i)
{
    double v;
    if (!ascii_take(s, len, i, p->is_list ? p->count_type : p->type, &v))
        return walk_error(w, "a value is missing or not a number (one entry per line)");
    if (!p->is_list)
        return check_value(w, p->role, v);
    if (v < 0)
        return walk_error(w, "a negative list count");
    if (p->role == ROLE_INDEX && v < 3)
        return walk_error(w, "a face with fewer than 3 vertices");
    for (double k = v; k > 0; k--) {
        if (!ascii_take(s, len, i, p->type, &v))
            return walk_error(w, "a list value is missing or not a number (one entry per line)");
        ptpb_status st = check_value(w, p->role, v);
        if (st)
            return st;
    }
    return PTPB_OK;
}

static ptpb_status ascii_entry(struct ply_walk *w, const struct ply_element *e)
{
    const char *s;
    size_t len, i = 0;
    if (!next_line(&w->c, &s, &len, 1))
        return walk_error(w, "the data ends before this entry (file cut short?)");
    if (strspn(s, " \t") >= len) /* assimp reads some blank lines as entries */
        return walk_error(w, "an empty line");
    if (memchr(s, 0, len))
        return walk_error(w, "a NUL byte in the data");
    for (int k = 0; k < e->n_props; k++) {
        ptpb_status st = ascii_prop(w, &e->props[k], s, len, &i);
        if (st)
            return st;
    }
    if (strspn(s + i, " \t") != len - i)
        return walk_error(w, "more values than the header declares on this entry's line");
    return PTPB_OK;
}

/* The fewest bytes an entry of e takes: binary, each scalar's size and each list's count;
 * ASCII, two characters (a digit and a separator) per value. */
static uint64_t min_entry_bytes(const struct ply_element *e, enum ply_format f)
{
    uint64_t n = 0;
    for (int k = 0; k < e->n_props; k++)
        n += f == PLY_ASCII ? 2 : ply_type_size(e->props[k].is_list ? e->props[k].count_type : e->props[k].type);
    return n;
}

/* Refuse declared counts the rest of the file cannot hold, before walking them. */
static ptpb_status ply_check_counts(const struct ply_walk *w)
{
    uint64_t need = 0, have = w->c.size - w->c.pos, n;
    for (int i = 0; i < w->h->n_elements; i++) {
        const struct ply_element *e = &w->h->el[i];
        if (!size_mul_ok(e->count, min_entry_bytes(e, w->h->format), &n) || !size_add_ok(need, n, &need) ||
            need > have + (w->h->format == PLY_ASCII)) /* ASCII: the last line may lack its "\n" */
            return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: the PLY header declares more entries than the "
                                             "file's %llu bytes of data can hold (file cut short?)", w->what,
                             (unsigned long long)have);
    }
    return PTPB_OK;
}

static ptpb_status ply_walk_data(struct ply_walk *w)
{
    ptpb_status st0 = ply_check_counts(w);
    if (st0)
        return st0;
    for (w->element = 0; w->element < w->h->n_elements; w->element++) {
        const struct ply_element *e = &w->h->el[w->element];
        for (w->entry = 0; w->entry < e->count; w->entry++) {
            ptpb_status st = PTPB_OK;
            if (w->h->format == PLY_ASCII)
                st = ascii_entry(w, e);
            else
                for (int k = 0; k < e->n_props && !st; k++)
                    st = binary_prop(w, &e->props[k]);
            if (st)
                return st;
        }
    }
    return PTPB_OK;
}

static ptpb_status check_ply(const struct mesh_file *m, const char *what)
{
    struct ply_header *h = calloc(1, sizeof *h);
    if (!h)
        return error_set(PTPB_ERR_MEMORY, "%s: out of memory", what);
    struct ply_walk w = {{m->data, m->size, 0, 0}, h, what, 0, 0};
    ptpb_status st = ply_read_header(&w.c, h, what);
    if (!st)
        st = ply_walk_data(&w);
    free(h);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* OBJ */

struct obj_counts {
    uint64_t v, vt, vn;
};

/* One index of a face/line/point token: "" (absent) is fine where optional. */
static int obj_index_ok(const char *s, size_t len, uint64_t defined, int optional)
{
    if (len == 0)
        return optional;
    char buf[24];
    if (len >= sizeof buf)
        return 0;
    memcpy(buf, s, len);
    buf[len] = 0;
    int neg = buf[0] == '-' || buf[0] == '+';
    uint64_t v;
    if (!parse_u64(buf + neg, &v) || v == 0)
        return 0;
    return v <= defined;
}

/* A token "v", "v/vt", "v//vn" or "v/vt/vn". */
static int obj_ref_ok(const char *s, size_t len, const struct obj_counts *n)
{
    const uint64_t defined[3] = {n->v, n->vt, n->vn};
    size_t b = 0;
    for (int k = 0; k < 3; k++) {
        size_t e = b;
        while (e < len && s[e] != '/')
            e++;
        if (!obj_index_ok(s + b, e - b, defined[k], k > 0))
            return 0;
        if (e == len)
            return 1;
        b = e + 1;
    }
    return 0;
}

static ptpb_status obj_line(struct mesh_file *m, const char *s, size_t len, struct obj_counts *n,
                            const struct cursor *c, const char *what)
{
    size_t i = strspn(s, " \t");
    if (i >= len)
        return PTPB_OK;
    size_t kw = i;
    while (i < len && s[i] != ' ' && s[i] != '\t')
        i++;
    size_t kl = i - kw;
#define KW(word) (kl == sizeof word - 1 && memcmp(s + kw, word, kl) == 0)
    if (KW("mtllib")) {
        m->data[s - m->data + kw] = '#'; /* a comment: assimp opens no material file */
        return PTPB_OK;
    }
    int is_v = KW("v"), refs = KW("f") ? 3 : KW("l") ? 2 : KW("p") ? 1 : 0; /* the fewest references */
    n->vt += KW("vt");
    n->vn += KW("vn");
#undef KW
    if (!is_v && !refs)
        return PTPB_OK;
    int count = 0;
    while (i < len) {
        while (i < len && (s[i] == ' ' || s[i] == '\t'))
            i++;
        size_t b = i;
        while (i < len && s[i] != ' ' && s[i] != '\t')
            i++;
        if (i == b)
            break;
        count++;
        if (is_v && count <= 3) {
            char buf[64];
            size_t tl = i - b < sizeof buf - 1 ? i - b : sizeof buf - 1;
            memcpy(buf, s + b, tl);
            buf[tl] = 0;
            if (!isfinite(strtod(buf, NULL)))
                return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: OBJ line %d: a vertex coordinate is not "
                                                 "finite", what, c->line);
        }
        if (refs && !obj_ref_ok(s + b, i - b, n))
            return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: OBJ line %d: an index that names no vertex, "
                                             "texture coordinate or normal defined before it", what, c->line);
    }
    if (refs && count < refs)
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: OBJ line %d: a face with fewer than 3 vertices "
                                         "(a line with fewer than 2, a point with none)", what, c->line);
    if (is_v && count < 3)
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: OBJ line %d: a vertex with fewer than 3 "
                                         "coordinates", what, c->line);
    n->v += is_v;
    return PTPB_OK;
}

static ptpb_status check_obj(struct mesh_file *m, const char *what)
{
    struct cursor c = {m->data, m->size, 0, 0};
    struct obj_counts n = {0, 0, 0};
    const char *s;
    size_t len;
    while (next_line(&c, &s, &len, 1)) {
        if (len > 0 && s[len - 1] == '\\')
            return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: OBJ line %d: a line continuation (\\) is not "
                                             "supported", what, c.line);
        ptpb_status st = obj_line(m, s, len, &n, &c, what);
        if (st)
            return st;
    }
    if (n.v > INT32_MAX / 3)
        return error_set(PTPB_ERR_SCENE, "%s: cannot load mesh: more vertices than ptpb can hold", what);
    return PTPB_OK;
}

ptpb_status mesh_file_check(struct mesh_file *m, const char *what)
{
    switch (m->format) {
    case MESH_PLY: return check_ply(m, what);
    case MESH_OBJ: return check_obj(m, what);
    }
    return error_set(PTPB_ERR_INTERNAL, "%s: unknown mesh format", what);
}
