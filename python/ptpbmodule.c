/* ptpbmodule.c - the Python module `ptpb`: render a scene from Python and get NumPy
 * arrays. A CPython extension over include/ptpb.h only (like the CLI, apps/ptpb.c);
 * docs/python.md is the user's reference.
 *
 *   ptpb.render(scene, *, threads=None, seed=None, set=None, progress=None, allow_outside=False) -> Result
 *   ptpb.load(dir) -> Result                  a render directory read back
 *   Result: .transient (H, W, T, 3) float32, .steady (H, W, 3) float64 (from
 *           steady.exr, float32 precision, when loaded), .times (T,) bin centres in ns, .meta (dict, as meta.json),
 *           .interrupted, .save(dir, *, exposure=0, auto_exposure=True, frames_every=1)
 *   ptpb.SceneError (a ValueError): a scene that does not load; the library's message
 *           (file, JSON path, offending value)
 *
 * Threads and the GIL: the render runs on the calling thread (and the library's OpenMP
 * workers) with the GIL released. progress(done, total) is called on the calling thread
 * with the GIL re-acquired (ptpb_render_options.on_progress: at most 4 times a second and
 * once at the end); an exception in it stops the render after the current pass and is
 * re-raised with the partial result on its `result` attribute. SIGINT: when called from
 * the main thread with Python's own SIGINT handler installed, render() swaps in a handler
 * that only sets the library's interrupt flag; after the render Python's handler is put
 * back and the signal re-raised, so Python's handler runs (by default: KeyboardInterrupt,
 * with the partial result on exc.result). Invariant: the scene and film of a Result are
 * owned by it and released with it. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ptpb.h"

static PyObject *scene_error; /* ptpb.SceneError */

/* ---------------------------------------------------------------------------------- */
/* Errors */

/* Raise the library's last error as the Python exception that fits its status. */
static PyObject *raise_status(ptpb_status st, int loading)
{
    const char *msg = ptpb_error_message();
    if (!*msg)
        msg = "unknown error";
    PyObject *type = PyExc_RuntimeError;
    switch (st) {
    case PTPB_OK: break;
    case PTPB_ERR_SYNTAX:
    case PTPB_ERR_SCENE: type = scene_error; break;
    case PTPB_ERR_ARGUMENT: type = loading ? scene_error : PyExc_ValueError; break;
    case PTPB_ERR_IO: type = PyExc_OSError; break;
    case PTPB_ERR_MEMORY: type = PyExc_MemoryError; break;
    case PTPB_ERR_INTERNAL: type = PyExc_RuntimeError; break;
    }
    PyErr_SetString(type, msg);
    return NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Result */

typedef struct {
    PyObject_HEAD
    ptpb_scene *scene; /* owned; NULL for a loaded result */
    ptpb_film *film;   /* owned; NULL for a loaded result */
    PyObject *transient, *steady, *times, *meta;
    int interrupted;
} result_object;

static void result_dealloc(result_object *r)
{
    Py_XDECREF(r->transient);
    Py_XDECREF(r->steady);
    Py_XDECREF(r->times);
    Py_XDECREF(r->meta);
    ptpb_film_destroy(r->film);
    ptpb_scene_destroy(r->scene);
    Py_TYPE(r)->tp_free((PyObject *)r);
}

static PyObject *result_repr(result_object *r)
{
    PyArrayObject *t = (PyArrayObject *)r->transient;
    npy_intp *d = PyArray_DIMS(t);
    return PyUnicode_FromFormat("<ptpb.Result transient (%zd, %zd, %zd, 3)%s>", (Py_ssize_t)d[0], (Py_ssize_t)d[1],
                                (Py_ssize_t)d[2], r->interrupted ? ", interrupted" : "");
}

/* save()'s arguments; *dir is a new reference (the path as bytes). */
static int output_options(PyObject *args, PyObject *kw, PyObject **dir, ptpb_output_options *o)
{
    static char *names[] = {"dir", "exposure", "auto_exposure", "frames_every", NULL};
    ptpb_output_options_default(o);
    *dir = NULL;
    return PyArg_ParseTupleAndKeywords(args, kw, "O&|$dpi:save", names, PyUnicode_FSConverter, dir,
                                       &o->exposure_ev, &o->auto_exposure, &o->frames_every)
               ? 0
               : -1;
}

static PyObject *result_save(result_object *r, PyObject *args, PyObject *kw)
{
    PyObject *dir;
    ptpb_output_options o;
    if (!r->film) {
        PyErr_SetString(PyExc_ValueError, "save: a loaded result has no film to write (copy the directory instead)");
        return NULL;
    }
    if (output_options(args, kw, &dir, &o))
        return NULL;
    ptpb_status st;
    ptpb_error_clear();
    Py_BEGIN_ALLOW_THREADS
    st = ptpb_write_outputs(r->film, r->scene, &o, PyBytes_AS_STRING(dir));
    Py_END_ALLOW_THREADS
    Py_DECREF(dir);
    if (st != PTPB_OK)
        return raise_status(st, 0);
    Py_RETURN_NONE;
}

static PyMethodDef result_methods[] = {
    {"save", (PyCFunction)(void (*)(void))result_save, METH_VARARGS | METH_KEYWORDS,
     "save(dir, *, exposure=0.0, auto_exposure=True, frames_every=1)\n--\n\n"
     "Write the CLI's outputs (transient.npy, steady.exr/.png, frames/, meta.json) into dir\n"
     "with the library's own writers, as `ptpb render -o dir` does."},
    {NULL, NULL, 0, NULL},
};

static PyObject *get_transient(result_object *r, void *c) { return Py_NewRef(r->transient); }
static PyObject *get_steady(result_object *r, void *c) { return Py_NewRef(r->steady); }
static PyObject *get_times(result_object *r, void *c) { return Py_NewRef(r->times); }
static PyObject *get_meta(result_object *r, void *c) { return Py_NewRef(r->meta); }
static PyObject *get_interrupted(result_object *r, void *c) { return PyBool_FromLong(r->interrupted); }

static PyGetSetDef result_getset[] = {
    {"transient", (getter)get_transient, NULL,
     "float32 (H, W, T, 3): radiance integrated over each time bin (W sr^-1 m^-2 ns)", NULL},
    {"steady", (getter)get_steady, NULL,
     "float64 (H, W, 3): radiance integrated over all times (loaded: steady.exr, float32 precision)", NULL},
    {"times", (getter)get_times, NULL, "float64 (T,): bin centres, ns", NULL},
    {"meta", (getter)get_meta, NULL, "dict: meta.json as save() would write it", NULL},
    {"interrupted", (getter)get_interrupted, NULL,
     "True if the render was stopped early by Ctrl-C or the progress callback (a stop at renderer.timeout "
     "is a normal end: meta[\"stop_reason\"] == \"timeout\")",
     NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject result_type = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "ptpb.Result",
    .tp_basicsize = sizeof(result_object),
    .tp_dealloc = (destructor)result_dealloc,
    .tp_repr = (reprfunc)result_repr,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A render: .transient, .steady, .times, .meta, .interrupted, .save(dir).",
    .tp_methods = result_methods,
    .tp_getset = result_getset,
};

/* ---------------------------------------------------------------------------------- */
/* Arrays */

static PyObject *times_array(double t_min_ns, double bin_ns, int bins)
{
    npy_intp n = bins;
    PyObject *a = PyArray_SimpleNew(1, &n, NPY_FLOAT64);
    if (!a)
        return NULL;
    double *t = PyArray_DATA((PyArrayObject *)a);
    for (int i = 0; i < bins; i++)
        t[i] = t_min_ns + (i + 0.5) * bin_ns;
    return a;
}

static PyObject *array_copy(int ndim, npy_intp *dims, int type, const void *src)
{
    PyObject *a = PyArray_SimpleNew(ndim, dims, type);
    if (a)
        memcpy(PyArray_DATA((PyArrayObject *)a), src, PyArray_NBYTES((PyArrayObject *)a));
    return a;
}

/* json.loads(text) */
static PyObject *json_loads(const char *text)
{
    PyObject *json = PyImport_ImportModule("json");
    if (!json)
        return NULL;
    PyObject *d = PyObject_CallMethod(json, "loads", "s", text);
    Py_DECREF(json);
    return d;
}

static PyObject *json_dumps(PyObject *obj)
{
    PyObject *json = PyImport_ImportModule("json");
    if (!json)
        return NULL;
    PyObject *s = PyObject_CallMethod(json, "dumps", "O", obj);
    Py_DECREF(json);
    return s;
}

/* A Result owning scene and film (also on failure: they are released). */
static PyObject *result_from_film(ptpb_scene *scene, ptpb_film *film)
{
    result_object *r = PyObject_New(result_object, &result_type);
    if (!r) {
        ptpb_film_destroy(film);
        ptpb_scene_destroy(scene);
        return NULL;
    }
    r->scene = scene;
    r->film = film;
    r->transient = r->steady = r->times = r->meta = NULL;
    r->interrupted = ptpb_film_interrupted(film);
    int w, h, bins;
    double t0, t1;
    ptpb_film_dims(film, &w, &h, &bins);
    ptpb_film_time_axis(film, &t0, &t1);
    npy_intp dims[4] = {h, w, bins, 3}, sdims[3] = {h, w, 3};
    r->transient = array_copy(4, dims, NPY_FLOAT32, ptpb_film_data(film));
    r->steady = r->transient ? array_copy(3, sdims, NPY_FLOAT64, ptpb_film_steady(film)) : NULL;
    r->times = r->steady ? times_array(t0, (t1 - t0) / bins, bins) : NULL;
    char *text = NULL;
    ptpb_error_clear();
    if (r->times && ptpb_meta_json(film, scene, NULL, &text) != PTPB_OK)
        raise_status(PTPB_ERR_INTERNAL, 0);
    r->meta = text ? json_loads(text) : NULL;
    ptpb_free(text);
    if (!r->meta) {
        Py_DECREF(r);
        return NULL;
    }
    return (PyObject *)r;
}

/* ---------------------------------------------------------------------------------- */
/* Scene arguments */

struct overrides {
    PyObject *strings; /* list of str "key.path=value" */
    const char **items;
    int n;
};

static void overrides_fini(struct overrides *o)
{
    Py_XDECREF(o->strings);
    PyMem_Free(o->items);
}

/* set: None, a dict {key.path: value} (value as JSON) or a sequence of "key=value". */
static int overrides_collect(PyObject *set, PyObject *list)
{
    if (PyDict_Check(set)) {
        PyObject *k, *v;
        Py_ssize_t pos = 0;
        while (PyDict_Next(set, &pos, &k, &v)) {
            if (!PyUnicode_Check(k)) {
                PyErr_SetString(PyExc_TypeError, "set: keys must be str (\"key.path\")");
                return -1;
            }
            PyObject *j = json_dumps(v);
            PyObject *s = j ? PyUnicode_FromFormat("%U=%U", k, j) : NULL;
            Py_XDECREF(j);
            if (!s || PyList_Append(list, s)) {
                Py_XDECREF(s);
                return -1;
            }
            Py_DECREF(s);
        }
        return 0;
    }
    PyObject *seq = PySequence_Fast(set, "set: expected a dict or a list of \"key.path=value\" strings");
    if (!seq)
        return -1;
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(seq); i++) {
        PyObject *s = PySequence_Fast_GET_ITEM(seq, i);
        if (!PyUnicode_Check(s) || PyUnicode_FindChar(s, '=', 0, PyUnicode_GET_LENGTH(s), 1) < 1) {
            PyErr_Format(PyExc_ValueError, "set: expected \"key.path=value\", got %R", s);
            Py_DECREF(seq);
            return -1;
        }
        if (PyList_Append(list, s)) {
            Py_DECREF(seq);
            return -1;
        }
    }
    Py_DECREF(seq);
    return 0;
}

static int overrides_init(struct overrides *o, PyObject *set)
{
    memset(o, 0, sizeof *o);
    o->strings = PyList_New(0);
    if (!o->strings || (set && set != Py_None && overrides_collect(set, o->strings)))
        return -1;
    Py_ssize_t n = PyList_GET_SIZE(o->strings);
    o->items = PyMem_Calloc(n ? (size_t)n : 1, sizeof *o->items);
    if (!o->items) {
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++)
        if (!(o->items[i] = PyUnicode_AsUTF8(PyList_GET_ITEM(o->strings, i))))
            return -1;
    o->n = (int)n;
    return 0;
}

/* Issue the loader's warnings (one per line) as Python UserWarnings. */
static int issue_warnings(const char *text)
{
    const char *p = text;
    while (p && *p) {
        const char *nl = strchr(p, '\n');
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        PyObject *line = PyUnicode_DecodeUTF8(p, (Py_ssize_t)len, "replace");
        if (!line)
            return -1;
        int rc = len ? PyErr_WarnEx(PyExc_UserWarning, PyUnicode_AsUTF8(line), 1) : 0;
        Py_DECREF(line);
        if (rc)
            return -1;
        p = nl ? nl + 1 : NULL;
    }
    return 0;
}

/* The scene text when `scene` is a dict or a str holding JSON; NULL (no error) for a path. */
static PyObject *scene_text(PyObject *scene)
{
    if (PyDict_Check(scene))
        return json_dumps(scene);
    if (PyUnicode_Check(scene)) {
        Py_ssize_t n = PyUnicode_GET_LENGTH(scene), i = 0;
        while (i < n && Py_UNICODE_ISSPACE(PyUnicode_READ_CHAR(scene, i)))
            i++;
        if (i < n && PyUnicode_READ_CHAR(scene, i) == '{')
            return Py_NewRef(scene);
    }
    return NULL;
}

struct load_call {
    const char *path;          /* a scene file, or NULL */
    ptpb_scene_text text;      /* else this */
    const struct overrides *o;
    FILE *warn;
    int allow_outside;         /* render(allow_outside=True) */
};

static ptpb_status load_now(const struct load_call *c, ptpb_scene **out)
{
    ptpb_load_options lo;
    ptpb_load_options_default(&lo);
    lo.overrides = c->o->items;
    lo.n_overrides = c->o->n;
    lo.warn_stream = c->warn;
    lo.allow_outside = c->allow_outside;
    return ptpb_scene_load_with(c->path, c->path ? NULL : &c->text, &lo, out);
}

/* Load scene (dict, JSON str, or path) with the overrides; warnings become UserWarnings. */
static ptpb_scene *load_scene(PyObject *scene, const struct overrides *o, int allow_outside)
{
    PyObject *text = scene_text(scene), *path = NULL;
    if (!text && PyErr_Occurred())
        return NULL;
    if (!text && !PyUnicode_FSConverter(scene, &path))
        return NULL;
    struct load_call c = {path ? PyBytes_AS_STRING(path) : NULL, {NULL, "<scene>", NULL}, o, NULL, allow_outside};
    if (text && !(c.text.text = PyUnicode_AsUTF8(text))) {
        Py_DECREF(text);
        return NULL;
    }
    char *warnings = NULL;
    size_t warn_size = 0;
    c.warn = open_memstream(&warnings, &warn_size);
    ptpb_scene *s = NULL;
    ptpb_error_clear();
    ptpb_status st;
    Py_BEGIN_ALLOW_THREADS
    st = load_now(&c, &s);
    Py_END_ALLOW_THREADS
    if (c.warn)
        fclose(c.warn);
    Py_XDECREF(text);
    Py_XDECREF(path);
    if (st != PTPB_OK)
        raise_status(st, 1);
    else if (warnings && issue_warnings(warnings)) {
        ptpb_scene_destroy(s);
        s = NULL;
    }
    free(warnings);
    return st == PTPB_OK ? s : NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Rendering: progress, SIGINT */

struct render_call {
    PyObject *progress;     /* callable or NULL */
    volatile int interrupt; /* the library's stop flag */
    int callback_failed;    /* progress raised: its exception is pending in exc */
    double last_done;       /* the last done reported (the end is reported once) */
    PyObject *exc[3];       /* the exception progress raised: type, value, traceback (owned) */
};

static void on_progress(void *user, double done, double total, const char *unit)
{
    struct render_call *c = user;
    (void)unit;
    if (!c->progress || c->callback_failed || (done == total && done == c->last_done))
        return;
    c->last_done = done;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *r = PyObject_CallFunction(c->progress, "dd", done, total);
    if (r) {
        Py_DECREF(r);
    } else {
        PyErr_Fetch(&c->exc[0], &c->exc[1], &c->exc[2]);
        c->callback_failed = 1;
        c->interrupt = 1;
    }
    PyGILState_Release(g);
}

static volatile int *volatile sigint_flag; /* the main thread's render, while it runs */

static void on_sigint(int sig)
{
    (void)sig;
    volatile int *f = sigint_flag;
    if (f)
        *f = 2;
}

/* Swap in on_sigint when on the main thread and Python's handler is the C handler (not
 * SIG_IGN / SIG_DFL). Returns 1 if swapped (*old holds Python's). */
static int sigint_take(struct render_call *c, struct sigaction *old)
{
    PyObject *threading = PyImport_ImportModule("threading");
    PyObject *cur = threading ? PyObject_CallMethod(threading, "current_thread", NULL) : NULL;
    PyObject *main = threading ? PyObject_CallMethod(threading, "main_thread", NULL) : NULL;
    int is_main = cur && cur == main;
    Py_XDECREF(cur);
    Py_XDECREF(main);
    Py_XDECREF(threading);
    PyErr_Clear();
    if (!is_main || sigaction(SIGINT, NULL, old) != 0)
        return 0;
    if (!(old->sa_flags & SA_SIGINFO) && (old->sa_handler == SIG_IGN || old->sa_handler == SIG_DFL))
        return 0;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sigemptyset(&sa.sa_mask);
    sigint_flag = &c->interrupt;
    if (sigaction(SIGINT, &sa, NULL) != 0) {
        sigint_flag = NULL;
        return 0;
    }
    return 1;
}

/* Put Python's handler back; re-raise a SIGINT that arrived meanwhile so it runs.
 * Returns -1 with an exception set if Python's handler raised. */
static int sigint_give_back(struct render_call *c, const struct sigaction *old)
{
    sigaction(SIGINT, old, NULL);
    sigint_flag = NULL;
    if (c->interrupt == 2)
        raise(SIGINT);
    return PyErr_CheckSignals();
}

struct render_args {
    int threads;
    int seed_set;
    unsigned long long seed;
};

static int parse_render_args(PyObject *threads, PyObject *seed, struct render_args *a)
{
    memset(a, 0, sizeof *a);
    if (threads && threads != Py_None) {
        long t = PyLong_AsLong(threads);
        if (t == -1 && PyErr_Occurred())
            return -1;
        if (t < 1 || t > 4096) {
            PyErr_Format(PyExc_ValueError, "threads: expected an integer >= 1, got %ld", t);
            return -1;
        }
        a->threads = (int)t;
    }
    if (seed && seed != Py_None) {
        a->seed = PyLong_AsUnsignedLongLong(seed);
        if (PyErr_Occurred()) {
            PyErr_Clear();
            PyErr_SetString(PyExc_ValueError, "seed: expected an integer 0 .. 2**64-1");
            return -1;
        }
        a->seed_set = 1;
    }
    return 0;
}

/* Attach a Result of the partial render to the pending exception as .result (scene and
 * film are consumed). */
static void raise_with_result(ptpb_scene *scene, ptpb_film *film)
{
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    PyObject *result = result_from_film(scene, film);
    PyErr_Clear();
    if (value && result && PyObject_SetAttrString(value, "result", result) < 0)
        PyErr_Clear();
    Py_XDECREF(result);
    PyErr_Restore(type, value, tb);
}

static PyObject *render_scene(ptpb_scene *scene, const struct render_args *a, PyObject *progress)
{
    struct render_call c = {progress, 0, 0, -1.0, {NULL, NULL, NULL}};
    ptpb_render_options ro;
    ptpb_render_options_default(&ro);
    ro.threads = a->threads;
    ro.seed_set = a->seed_set;
    ro.seed = a->seed;
    ro.interrupt = &c.interrupt;
    ro.on_progress = on_progress;
    ro.user = &c;
    struct sigaction old;
    int swapped = sigint_take(&c, &old);
    /* a signal that reached Python's handler before the swap: handle it now */
    if (PyErr_CheckSignals() < 0) {
        if (swapped) { /* put Python's handler back; a SIGINT meanwhile is handled later */
            sigaction(SIGINT, &old, NULL);
            sigint_flag = NULL;
            if (c.interrupt == 2)
                raise(SIGINT);
        }
        ptpb_scene_destroy(scene);
        return NULL;
    }
    ptpb_film *film = NULL;
    ptpb_status st;
    ptpb_error_clear();
    Py_BEGIN_ALLOW_THREADS
    st = ptpb_render(scene, &ro, &film);
    Py_END_ALLOW_THREADS
    int signal_raised = swapped ? sigint_give_back(&c, &old) : 0;
    if (c.callback_failed) {
        PyErr_Restore(c.exc[0], c.exc[1], c.exc[2]); /* progress's exception wins */
        signal_raised = -1;
    }
    if (st != PTPB_OK) {
        ptpb_scene_destroy(scene);
        return signal_raised ? NULL : raise_status(st, 0);
    }
    if (signal_raised) {
        raise_with_result(scene, film);
        return NULL;
    }
    return result_from_film(scene, film);
}

static PyObject *py_render(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"scene", "threads", "seed", "set", "progress", "allow_outside", NULL};
    PyObject *scene, *threads = NULL, *seed = NULL, *set = NULL, *progress = NULL;
    int allow_outside = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|$OOOOp:render", names, &scene, &threads, &seed, &set, &progress,
                                     &allow_outside))
        return NULL;
    if (progress == Py_None)
        progress = NULL;
    if (progress && !PyCallable_Check(progress)) {
        PyErr_SetString(PyExc_TypeError, "progress: expected a callable progress(done, total)");
        return NULL;
    }
    struct render_args a;
    if (parse_render_args(threads, seed, &a))
        return NULL;
    struct overrides o;
    ptpb_scene *s = NULL;
    if (overrides_init(&o, set) == 0)
        s = load_scene(scene, &o, allow_outside);
    overrides_fini(&o);
    return s ? render_scene(s, &a, progress) : NULL;
}

/* ---------------------------------------------------------------------------------- */
/* load(dir) */

static PyObject *read_meta(const char *dir)
{
    PyObject *io = PyImport_ImportModule("io");
    PyObject *path = PyUnicode_FromFormat("%s/meta.json", dir);
    PyObject *file = path && io ? PyObject_CallMethod(io, "open", "Osis", path, "r", -1, "utf-8") : NULL;
    Py_XDECREF(io);
    Py_XDECREF(path);
    if (!file)
        return NULL;
    PyObject *json = PyImport_ImportModule("json");
    PyObject *meta = json ? PyObject_CallMethod(json, "load", "O", file) : NULL;
    PyObject *closed = PyObject_CallMethod(file, "close", NULL);
    Py_XDECREF(closed);
    Py_DECREF(file);
    Py_XDECREF(json);
    if (meta && !PyDict_Check(meta)) {
        PyErr_Format(PyExc_ValueError, "%s/meta.json: not a JSON object", dir);
        Py_CLEAR(meta);
    }
    return meta;
}

static int meta_number(PyObject *obj, const char *key, double *out)
{
    PyObject *v = obj && PyDict_Check(obj) ? PyDict_GetItemString(obj, key) : NULL;
    if (!v || !PyNumber_Check(v) || PyBool_Check(v))
        return 0;
    *out = PyFloat_AsDouble(v);
    return !PyErr_Occurred();
}

/* transient.npy's shape, and meta.json's time axis once checked against it */
struct cube_info {
    int ndim;
    size_t shape[8];
    double t0, bin; /* t_min_ns, bin_width_ns */
};

/* Check meta.json against the cube (shape, bins, time axis); fills cube->t0, bin. */
static int check_meta(const char *dir, PyObject *meta, struct cube_info *cube)
{
    PyObject *time = PyDict_GetItemString(meta, "time");
    const size_t *shape = cube->shape;
    int ndim = cube->ndim;
    double *t0 = &cube->t0, *bin = &cube->bin;
    double bins, t1;
    if (!meta_number(time, "t_min_ns", t0) || !meta_number(time, "bin_width_ns", bin) ||
        !meta_number(time, "bins", &bins) || !meta_number(time, "t_max_ns", &t1)) {
        PyErr_Format(PyExc_ValueError, "%s/meta.json: no time axis (time.t_min_ns, t_max_ns, bins, bin_width_ns)",
                     dir);
        return -1;
    }
    if (ndim != 4 || shape[3] != 3 || (double)shape[2] != bins) {
        PyErr_Format(PyExc_ValueError, "%s: transient.npy has %d dims (bins %zu), meta.json says (H, W, %.0f, 3)", dir,
                     ndim, ndim >= 3 ? shape[2] : 0, bins);
        return -1;
    }
    double tol = 1e-9 * (fabs(t1) + fabs(*t0) + 1.0);
    if (bins >= 1 && isfinite(t1) && fabs(*t0 + bins * *bin - t1) > tol) {
        PyErr_Format(PyExc_ValueError, "%s/meta.json: time axis disagrees: t_min + bins * bin_width != t_max", dir);
        return -1;
    }
    PyObject *msh = PyDict_GetItemString(meta, "shape");
    if (msh) {
        PyObject *want = Py_BuildValue("[nnnn]", (Py_ssize_t)shape[0], (Py_ssize_t)shape[1], (Py_ssize_t)shape[2],
                                       (Py_ssize_t)3);
        int eq = want ? PyObject_RichCompareBool(msh, want, Py_EQ) : -1;
        Py_XDECREF(want);
        if (eq != 1) {
            if (eq == 0)
                PyErr_Format(PyExc_ValueError, "%s: meta.json shape %R disagrees with transient.npy (%zu, %zu, %zu, 3)",
                             dir, msh, shape[0], shape[1], shape[2]);
            return -1;
        }
    }
    return 0;
}

/* dir/steady.exr as float64 (H, W, 3), which must match the cube's H, W; None if the
 * directory has no steady.exr. */
static PyObject *read_steady(const char *dir, int w, int h)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/steady.exr", dir);
    FILE *f = fopen(path, "rb");
    if (!f)
        return Py_NewRef(Py_None);
    fclose(f);
    float *rgb = NULL;
    int ew = 0, eh = 0;
    ptpb_status st;
    ptpb_error_clear();
    Py_BEGIN_ALLOW_THREADS
    st = ptpb_exr_read_rgb(path, &rgb, &ew, &eh);
    Py_END_ALLOW_THREADS
    if (st != PTPB_OK)
        return raise_status(st, 0);
    PyObject *a = NULL;
    if (ew != w || eh != h) {
        PyErr_Format(PyExc_ValueError, "%s: %d x %d pixels, transient.npy has %d x %d", path, ew, eh, w, h);
    } else {
        npy_intp dims[3] = {h, w, 3};
        a = PyArray_SimpleNew(3, dims, NPY_FLOAT64);
        double *d = a ? PyArray_DATA((PyArrayObject *)a) : NULL;
        for (size_t i = 0; d && i < (size_t)w * h * 3; i++)
            d[i] = rgb[i];
    }
    ptpb_free(rgb);
    return a;
}

static PyObject *py_load(PyObject *self, PyObject *arg)
{
    PyObject *dir_bytes;
    if (!PyUnicode_FSConverter(arg, &dir_bytes))
        return NULL;
    const char *dir = PyBytes_AS_STRING(dir_bytes);
    PyObject *meta = read_meta(dir);
    char path[4096];
    snprintf(path, sizeof path, "%s/transient.npy", dir);
    float *data = NULL;
    struct cube_info cube = {0, {0}, 0.0, 0.0};
    const size_t *shape = cube.shape;
    ptpb_status st = PTPB_OK;
    if (meta) {
        ptpb_error_clear();
        Py_BEGIN_ALLOW_THREADS
        st = ptpb_npy_read_f32(path, &data, &cube.ndim, cube.shape);
        Py_END_ALLOW_THREADS
        if (st != PTPB_OK)
            raise_status(st, 0);
    }
    result_object *r = NULL;
    if (data && check_meta(dir, meta, &cube) == 0 && (r = PyObject_New(result_object, &result_type))) {
        npy_intp dims[4] = {(npy_intp)shape[0], (npy_intp)shape[1], (npy_intp)shape[2], 3};
        r->scene = NULL;
        r->film = NULL;
        r->steady = read_steady(dir, (int)shape[1], (int)shape[0]);
        r->meta = Py_NewRef(meta);
        r->transient = array_copy(4, dims, NPY_FLOAT32, data);
        r->times = times_array(cube.t0, cube.bin, (int)shape[2]);
        PyObject *in = PyDict_GetItemString(meta, "interrupted");
        r->interrupted = in && PyObject_IsTrue(in) == 1;
        if (!r->transient || !r->times || !r->steady)
            Py_CLEAR(r);
    }
    ptpb_free(data);
    Py_XDECREF(meta);
    Py_DECREF(dir_bytes);
    return (PyObject *)r;
}

/* ---------------------------------------------------------------------------------- */
/* Module */

static PyMethodDef module_methods[] = {
    {"render", (PyCFunction)(void (*)(void))py_render, METH_VARARGS | METH_KEYWORDS,
     "render(scene, *, threads=None, seed=None, set=None, progress=None, allow_outside=False)\n--\n\n"
     "Render scene (a dict, a JSON string or a path to a scene file) and return a Result.\n"
     "threads: worker threads (default: the scene's renderer.threads, else all cores);\n"
     "seed: random seed (default: renderer.seed); set: overrides as for `ptpb render --set`,\n"
     "a dict {\"camera.resolution\": [32, 32]} or a list [\"renderer.spp=16\"];\n"
     "progress: progress(done, total), called as the render advances; allow_outside: let the\n"
     "scene read files (meshes) by absolute paths or outside its directory (as --allow-outside).\n"
     "Raises SceneError for a scene that does not load; KeyboardInterrupt (with .result,\n"
     "the partial render) on Ctrl-C."},
    {"load", (PyCFunction)py_load, METH_O,
     "load(dir)\n--\n\n"
     "Read a render directory (meta.json, transient.npy, steady.exr) back into a Result,\n"
     "checking that meta.json and the cube agree (shape, bins, time axis)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "ptpb",
    "ptpb: transient (time-resolved) rendering of participating media; NumPy results.\n"
    "Units: metres, nanoseconds. See docs/python.md.",
    -1, module_methods, NULL, NULL, NULL, NULL,
};

#ifndef PTPB_PYTHON_BUILT_FOR
#define PTPB_PYTHON_BUILT_FOR "the python3 that has numpy"
#endif

PyMODINIT_FUNC PyInit_ptpb(void)
{
    if (_import_array() < 0) {
        PyObject *type, *value, *tb;
        PyErr_Fetch(&type, &value, &tb);
        PyErr_Format(PyExc_ImportError,
                     "ptpb needs numpy, which this interpreter cannot import (%S); the module was built for "
                     "%s: run that one (or rebuild with -DPTPB_PYTHON=<this python>, which needs numpy)",
                     value ? value : Py_None, PTPB_PYTHON_BUILT_FOR);
        Py_XDECREF(type);
        Py_XDECREF(value);
        Py_XDECREF(tb);
        return NULL;
    }
    if (PyType_Ready(&result_type) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module_def);
    if (!m)
        return NULL;
    scene_error = PyErr_NewExceptionWithDoc("ptpb.SceneError",
                                            "A scene that does not load: the message names the file, the JSON path "
                                            "and the offending value.",
                                            PyExc_ValueError, NULL);
    if (!scene_error || PyModule_AddObjectRef(m, "SceneError", scene_error) < 0 ||
        PyModule_AddObjectRef(m, "Result", (PyObject *)&result_type) < 0 ||
        PyModule_AddStringConstant(m, "__version__", PTPB_VERSION) < 0 ||
        PyModule_AddObject(m, "SPEED_OF_LIGHT_M_PER_NS", PyFloat_FromDouble(PTPB_SPEED_OF_LIGHT_M_PER_NS)) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
